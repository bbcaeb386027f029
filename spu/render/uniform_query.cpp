#include "uniform_query.h"

#include <string>

namespace tessera::render {

int uniform_components(GLenum type) {
  switch (type) {
    case 0x8B50:  // GL_FLOAT_VEC2
    case 0x8B53:  // GL_INT_VEC2
    case 0x8B57:  // GL_BOOL_VEC2
    case 0x8DC6:  // GL_UNSIGNED_INT_VEC2
    case 0x8FFC:  // GL_DOUBLE_VEC2
      return 2;
    case 0x8B51:  // GL_FLOAT_VEC3
    case 0x8B54:  // GL_INT_VEC3
    case 0x8B58:  // GL_BOOL_VEC3
    case 0x8DC7:  // GL_UNSIGNED_INT_VEC3
    case 0x8FFD:  // GL_DOUBLE_VEC3
      return 3;
    case 0x8B52:  // GL_FLOAT_VEC4
    case 0x8B55:  // GL_INT_VEC4
    case 0x8B59:  // GL_BOOL_VEC4
    case 0x8DC8:  // GL_UNSIGNED_INT_VEC4
    case 0x8FFE:  // GL_DOUBLE_VEC4
    case 0x8B5A:  // GL_FLOAT_MAT2
    case 0x8F46:  // GL_DOUBLE_MAT2
      return 4;
    case 0x8B65:  // GL_FLOAT_MAT2x3
    case 0x8B67:  // GL_FLOAT_MAT3x2
    case 0x8F49:  // GL_DOUBLE_MAT2x3
    case 0x8F4B:  // GL_DOUBLE_MAT3x2
      return 6;
    case 0x8B66:  // GL_FLOAT_MAT2x4
    case 0x8B69:  // GL_FLOAT_MAT4x2
    case 0x8F4A:  // GL_DOUBLE_MAT2x4
    case 0x8F4D:  // GL_DOUBLE_MAT4x2
      return 8;
    case 0x8B5B:  // GL_FLOAT_MAT3
    case 0x8F47:  // GL_DOUBLE_MAT3
      return 9;
    case 0x8B68:  // GL_FLOAT_MAT3x4
    case 0x8B6A:  // GL_FLOAT_MAT4x3
    case 0x8F4C:  // GL_DOUBLE_MAT3x4
    case 0x8F4E:  // GL_DOUBLE_MAT4x3
      return 12;
    case 0x8B5C:  // GL_FLOAT_MAT4
    case 0x8F48:  // GL_DOUBLE_MAT4
      return 16;
  }
  return 1;  // scalars, samplers, images, atomic counters
}

GLint get_uniform_data(const DispatchTable& gl, GLuint program, GLint location, GLenum type,
                       GLuint* data) {
  int components = 0;
  GLint count = 0, longest = 0;
  if (location >= 0 && gl.glIsProgram(program)) {
    gl.glGetProgramiv(program, 0x8B86 /* GL_ACTIVE_UNIFORMS */, &count);
    gl.glGetProgramiv(program, 0x8B87 /* GL_ACTIVE_UNIFORM_MAX_LENGTH */, &longest);
  }
  std::string name(std::size_t(longest > 0 ? longest : 1) + 16, '\0');
  for (GLint u = 0; u < count && !components; ++u) {
    GLsizei length = 0;
    GLint size = 0;
    GLenum utype = 0;
    gl.glGetActiveUniform(program, GLuint(u), GLsizei(name.size()), &length, &size, &utype,
                          name.data());
    std::string base(name.data(), std::size_t(length > 0 ? length : 0));
    if (base.size() > 3 && base.compare(base.size() - 3, 3, "[0]") == 0)
      base.resize(base.size() - 3);
    // An array's elements have locations of their own, not necessarily consecutive.
    for (GLint e = 0; e < size && !components; ++e) {
      std::string element = size > 1 ? base + "[" + std::to_string(e) + "]" : base;
      if (gl.glGetUniformLocation(program, element.c_str()) == location)
        components = uniform_components(utype);
    }
  }
  // 32 words hold any answer; one where GL finds no uniform writes nothing but its error.
  switch (type) {
    case 0x1404:  // GL_INT
      gl.glGetUniformiv(program, location, reinterpret_cast<GLint*>(data));
      break;
    case 0x1405:  // GL_UNSIGNED_INT
      gl.glGetUniformuiv(program, location, data);
      break;
    case 0x140A:  // GL_DOUBLE
      gl.glGetUniformdv(program, location, reinterpret_cast<GLdouble*>(data));
      break;
    default:
      gl.glGetUniformfv(program, location, reinterpret_cast<GLfloat*>(data));
      break;
  }
  return components;
}

}  // namespace tessera::render
