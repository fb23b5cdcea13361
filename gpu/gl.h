// The one place gpu/ gets GL declarations from: the loader glad generates at build time. Every
// GL call goes through its function pointers (libOSMesa also exports gl* symbols itself).
#pragma once

#include <glad/gl.h>
