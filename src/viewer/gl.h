#pragma once
// The OpenGL 3.3 core declarations used inside the viewer (Mesa exports the functions; the build defines
// GL_GLEXT_PROTOTYPES). Private to src/viewer and src/app.
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>
