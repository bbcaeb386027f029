/* Tessera's Chromium extensions for applications: GL_CR_synchronization (barriers and
 * semaphores across the processes of a parallel program) and GL_CR_chromium_parameters
 * (bounding boxes for tilesort, perf SPU requests). The token values are Chromium 1.9's, so
 * programs written for Chromium build unchanged.
 *
 * Get the functions with glXGetProcAddress; define TESSERA_CR_PROTOTYPES to declare them
 * directly (the faker exports them). Plain C, usable from C and C++. */
#ifndef TESSERA_CR_H
#define TESSERA_CR_H

#include <GL/gl.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifndef GL_CR_synchronization
#define GL_CR_synchronization 1
typedef void (*PFNGLBARRIERCREATECRPROC)(GLuint name, GLuint count);
typedef void (*PFNGLBARRIERDESTROYCRPROC)(GLuint name);
typedef void (*PFNGLBARRIEREXECCRPROC)(GLuint name);
typedef void (*PFNGLSEMAPHORECREATECRPROC)(GLuint name, GLuint count);
typedef void (*PFNGLSEMAPHOREDESTROYCRPROC)(GLuint name);
typedef void (*PFNGLSEMAPHOREPCRPROC)(GLuint name);
typedef void (*PFNGLSEMAPHOREVCRPROC)(GLuint name);
#ifdef TESSERA_CR_PROTOTYPES
void glBarrierCreateCR(GLuint name, GLuint count);
void glBarrierDestroyCR(GLuint name);
void glBarrierExecCR(GLuint name);
void glSemaphoreCreateCR(GLuint name, GLuint count);
void glSemaphoreDestroyCR(GLuint name);
void glSemaphorePCR(GLuint name);
void glSemaphoreVCR(GLuint name);
#endif
#endif

#ifndef GL_CR_chromium_parameters
#define GL_CR_chromium_parameters 1
typedef void (*PFNGLCHROMIUMPARAMETERICRPROC)(GLenum target, GLint value);
typedef void (*PFNGLCHROMIUMPARAMETERFCRPROC)(GLenum target, GLfloat value);
typedef void (*PFNGLCHROMIUMPARAMETERVCRPROC)(GLenum target, GLenum type, GLsizei count,
                                              const void* values);
typedef void (*PFNGLGETCHROMIUMPARAMETERVCRPROC)(GLenum target, GLuint index, GLenum type,
                                                 GLsizei count, void* values);
#ifdef TESSERA_CR_PROTOTYPES
void glChromiumParameteriCR(GLenum target, GLint value);
void glChromiumParameterfCR(GLenum target, GLfloat value);
void glChromiumParametervCR(GLenum target, GLenum type, GLsizei count, const void* values);
void glGetChromiumParametervCR(GLenum target, GLuint index, GLenum type, GLsizei count,
                               void* values);
#endif
#endif

/* GL_CR_bounding_box: glChromiumParametervCR(GL_OBJECT_BBOX_CR, GL_FLOAT, 6,
 * {xmin, ymin, zmin, xmax, ymax, zmax}) in object coordinates bounds the draws that follow;
 * GL_DEFAULT_BBOX_CR (count 0) goes back to bounds computed from the vertices;
 * GL_SCREEN_BBOX_CR takes {xmin, ymin, xmax, ymax} in normalized device coordinates. */
#define GL_DEFAULT_BBOX_CR 0x8AF1
#define GL_SCREEN_BBOX_CR 0x8AF2
#define GL_OBJECT_BBOX_CR 0x8AF3

/* GL_CR_tilesort_info, answered by tilesort through glGetChromiumParametervCR. */
#define GL_MURAL_SIZE_CR 0x8AF5
#define GL_NUM_SERVERS_CR 0x8AF6
#define GL_NUM_TILES_CR 0x8AF7
#define GL_TILE_BOUNDS_CR 0x8AF8

/* GL_CR_performance_info, for the perf SPU. */
#define GL_PERF_DUMP_COUNTERS_CR 0x8AFF
#define GL_PERF_SET_TOKEN_CR 0x8B00
#define GL_PERF_SET_DUMP_ON_SWAP_CR 0x8B01
#define GL_PERF_SET_DUMP_ON_FINISH_CR 0x8B02
#define GL_PERF_SET_DUMP_ON_FLUSH_CR 0x8B03

#ifdef __cplusplus
}
#endif

#endif /* TESSERA_CR_H */
