#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tessera/scenegraph/parallel.h"

namespace sg = tessera::scenegraph;

namespace {

std::string error_of(const char* r, const char* s, std::optional<int> rank = {},
                     std::optional<int> size = {}) {
  try {
    sg::rank_size_from(r, s, rank, size);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

std::vector<std::string> g_calls;
void create(GLuint name, GLuint count) {
  g_calls.push_back("create " + std::to_string(name) + " " + std::to_string(count));
}
void exec(GLuint name) {
  g_calls.push_back("exec " + std::to_string(name));
}
void destroy(GLuint name) {
  g_calls.push_back("destroy " + std::to_string(name));
}
void sem(GLuint, GLuint) {}
void sem1(GLuint) {}

sg::CrFunctions recording() {
  sg::CrFunctions f;
  f.barrier_create = create;
  f.barrier_exec = exec;
  f.barrier_destroy = destroy;
  f.semaphore_create = sem;
  f.semaphore_destroy = sem1;
  f.semaphore_p = sem1;
  f.semaphore_v = sem1;
  return f;
}

}  // namespace

TEST(SceneGraphParallel, RankAndSizeFromTheEnvironment) {
  sg::RankSize rs = sg::rank_size_from(nullptr, nullptr, {}, {});
  EXPECT_EQ(rs.rank, 0);
  EXPECT_EQ(rs.size, 1);
  rs = sg::rank_size_from("3", "4", {}, {});
  EXPECT_EQ(rs.rank, 3);
  EXPECT_EQ(rs.size, 4);
  // The options win over the environment.
  rs = sg::rank_size_from("3", "4", 1, 2);
  EXPECT_EQ(rs.rank, 1);
  EXPECT_EQ(rs.size, 2);
}

TEST(SceneGraphParallel, BadRanksAreClearErrors) {
  EXPECT_NE(error_of("x", "2").find("CR_RANK='x' is not a number"), std::string::npos);
  EXPECT_NE(error_of("0", "0").find("CR_SIZE=0"), std::string::npos);
  EXPECT_NE(error_of("4", "4").find("CR_RANK 4 is not a rank of 4"), std::string::npos);
  EXPECT_NE(error_of(nullptr, nullptr, 2, {}).find("--rank 2 is not a rank of 1"),
            std::string::npos);
  EXPECT_NE(error_of(nullptr, nullptr, {}, 0).find("--ranks 0"), std::string::npos);
}

TEST(SceneGraphParallel, ManyRanksNeedSynchronization) {
  try {
    sg::Parallel p({0, 2}, sg::CrFunctions{});
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("GL_CR_synchronization"), std::string::npos);
  }
  // One rank runs anywhere; barriers are not sent.
  sg::Parallel one({0, 1}, sg::CrFunctions{});
  EXPECT_FALSE(one.synchronizing());
  one.barrier_create(5);
  one.barrier_exec(5);
}

TEST(SceneGraphParallel, BarriersCountEveryRank) {
  g_calls.clear();
  sg::Parallel p({2, 3}, recording());
  EXPECT_TRUE(p.synchronizing());
  p.barrier_create(7);
  p.barrier_exec(7);
  p.barrier_destroy(7);
  EXPECT_EQ(g_calls, (std::vector<std::string>{"create 7 3", "exec 7", "destroy 7"}));
  g_calls.clear();
  sg::Parallel one({0, 1}, recording());
  one.barrier_create(7);
  one.barrier_exec(7);
  EXPECT_TRUE(g_calls.empty());
}
