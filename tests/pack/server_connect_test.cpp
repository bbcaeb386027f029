#include "server_connect.h"

#include <gtest/gtest.h>

namespace tessera::pack {
namespace {

net::ServerInfo mesa_info(bool es) {
  net::ServerInfo i;
  i.version = "4.5 (Compatibility Profile) Mesa 22.3.6";
  i.extensions = "GL_ARB_compatibility GL_KHR_debug";
  i.core_version = "4.5 (Core Profile) Mesa 22.3.6";
  if (es) {
    i.es_version = "OpenGL ES 3.2 Mesa 22.3.6";
    i.es_shading_language_version = "OpenGL ES GLSL ES 3.20";
    i.es_extensions = "GL_EXT_blend_minmax GL_KHR_debug";
  }
  return i;
}

TEST(ServerMakes, EsContextsOfTheVersionsThatExistUpToTheServers) {
  net::ServerInfo i = mesa_info(true);
  EXPECT_TRUE(server_makes_es(i, 2, 0));
  EXPECT_TRUE(server_makes_es(i, 3, 0));
  EXPECT_TRUE(server_makes_es(i, 3, 2));
  EXPECT_FALSE(server_makes_es(i, 1, 1));  // ES 1 is not offered
  EXPECT_FALSE(server_makes_es(i, 2, 1));  // no such version
  EXPECT_FALSE(server_makes_es(i, 3, 3));
  i.es_version = "OpenGL ES 3.0 Mesa";
  EXPECT_FALSE(server_makes_es(i, 3, 1));
  EXPECT_FALSE(server_makes_es(mesa_info(false), 2, 0));  // a server without ES contexts
}

TEST(ServerString, AnEsContextAnswersWhatTheServersEsContextsSay) {
  net::ServerInfo i = mesa_info(true);
  EXPECT_EQ(*server_string(i, 0x1F02, false, true), "OpenGL ES 3.2 Mesa 22.3.6");
  EXPECT_EQ(*server_string(i, 0x1F03, false, true), "GL_EXT_blend_minmax GL_KHR_debug");
  EXPECT_EQ(*server_string(i, 0x8B8C, false, true), "OpenGL ES GLSL ES 3.20");
  EXPECT_EQ(*server_string(i, 0x1F02, true, false), "4.5 (Core Profile) Mesa 22.3.6");
  EXPECT_EQ(*server_string(i, 0x1F02), "4.5 (Compatibility Profile) Mesa 22.3.6");
}

}  // namespace
}  // namespace tessera::pack
