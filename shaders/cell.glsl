// The cell of a continuous coordinate, for the kernels that bin (χ²'s histogram, the measured
// tables' bins). f32 only: the catalogue's f64 build promotes brdf/, so this lives outside it.
#ifndef CELL_GLSL
#define CELL_GLSL

// The cell of x among n cells of width 1: floor(x) within [0, n - 1] (0 for NaN), for n <= 2^23.
// floor(c) + 2^23 is exact there, so its bits less 2^23's are the integer: vector instructions,
// where llvmpipe (LLVM 15) converts float to int or uint lane by lane (a saturating conversion).
// Twin: cpu::cell::floor_index.
uint floor_index(float x, uint n) {
    float c = x > 0.0 ? min(x, float(n - 1u)) : 0.0;
    return floatBitsToUint(floor(c) + 8388608.0) - 0x4B000000u;
}

#endif
