#pragma once

// The server's half of glGetUniform*v (crGetUniformData): the uniform at a location is looked
// up among the program's active uniforms, so that the client learns how many components the
// answer has (the registry cannot say: the uniform's type decides it).

#include "tessera/dispatch/command_info.h"

namespace tessera::render {

// Reads the uniform at `location` of `program` with the glGetUniform*v of `type` (GL_FLOAT,
// GL_INT, GL_UNSIGNED_INT, GL_DOUBLE) into `data` (32 words) and returns its component count.
// A location that names no active uniform is passed to GL all the same, so that GL raises its
// error; the result is then 0.
GLint get_uniform_data(const DispatchTable& gl, GLuint program, GLint location, GLenum type,
                       GLuint* data);

// Components of a uniform of GLSL type `type` (GL_FLOAT_VEC3, GL_DOUBLE_MAT4, a sampler, ...).
int uniform_components(GLenum type);

}  // namespace tessera::render
