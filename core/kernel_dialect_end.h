// Ends a block of kernel sources compiled as C++ (core/kernel_dialect.h).
#undef IN
#undef OUT
#undef INOUT
#undef KCONST
#undef UNIFORM
