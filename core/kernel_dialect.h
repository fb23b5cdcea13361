// The C++ half of the kernel dialect (the GLSL half is share/shaders/kernel/dialect.glsl): lets
// the kernel sources under share/shaders/kernel/ compile as C++ in double precision, with GLM
// standing in for GLSL's vector types and built-in functions. Include it only inside
// namespace isopoint::kernel (after <glm/glm.hpp> at global scope), before kernel files, and
// core/kernel_dialect_end.h after them; it may be included again for another block.

using real = double;
using vec2 = glm::dvec2;
using vec3 = glm::dvec3;
using vec4 = glm::dvec4;
using mat3 = glm::dmat3;
using mat4 = glm::dmat4;
using ivec3 = glm::ivec3;
using glm::abs;
using glm::ceil;
using glm::clamp;
using glm::cross;
using glm::determinant;
using glm::dot;
using glm::exp;
using glm::floor;
using glm::inverse;
using glm::isinf;
using glm::isnan;
using glm::length;
using glm::log;
using glm::max;
using glm::min;
using glm::normalize;
using glm::outerProduct;
using glm::sqrt;

#ifndef KCONST
#define IN(T) const T&
#define OUT(T) T&
#define INOUT(T) T&
#define KCONST constexpr
#define UNIFORM
#endif
