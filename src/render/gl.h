// OpenGL 3.3/4.5 core entry points. GLVND's libOpenGL exports every core function, so no loader
// is needed: the same calls reach Mesa through an EGL or a GLX (GLFW) context.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>
