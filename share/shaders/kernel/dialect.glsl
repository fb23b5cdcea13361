// The GLSL half of the kernel dialect (the C++ half is core/kernel_dialect.h). Files under
// kernel/ are written once in this dialect and compiled twice: as GLSL in float here, and as C++
// in double for the CPU reference, so the twins cannot drift (the PNanoVDB approach).
//   real          the scalar type (float here, double in C++); vec*/mat*/ivec3 follow it
//   IN(T)         a by-value parameter; OUT(T), INOUT(T) the GLSL qualifiers (references in C++)
//   KCONST        a shared compile-time constant
//   UNIFORM       a per-draw parameter (a struct member in C++)
#define real float
#define IN(T) in T
#define OUT(T) out T
#define INOUT(T) inout T
#define KCONST const
#define UNIFORM uniform
