// The output stores of the evaluation kernel and the write probe, binding 3 of eval.comp
// (OUT_BINDING overrides it): 32 bytes (two 16-byte words) at a time. The host picks the form per
// device (eval::OutputStores):
//   default: two vec4 stores: the usual coalesced store on GPUs and on Mesa 22's llvmpipe;
//   STORE_PAIRS64: the same 32 bytes as one store of four 64-bit words. Mesa 25's llvmpipe
//     compiles each stored component into a bounds-checked scalar store per lane, and each store
//     instruction into a mask test and a descriptor reload per lane, so few, wide components are
//     cheapest (benches/NOTES.md, attempts 24 and 32). Bits are kept exactly.
#ifndef STORE_GLSL
#define STORE_GLSL

#ifndef OUT_BINDING
#define OUT_BINDING 3
#endif

#ifdef STORE_PAIRS64
#extension GL_ARB_gpu_shader_int64 : require
layout(std430, set = 0, binding = OUT_BINDING) writeonly buffer OutBuf { u64vec4 outq[]; };
// 32 bytes: the 16-byte words i and i + 1 (i even).
void store_vec4x2(uint i, vec4 a, vec4 b) {
    outq[i >> 1u] = u64vec4(packUint2x32(floatBitsToUint(a.xy)), packUint2x32(floatBitsToUint(a.zw)),
                            packUint2x32(floatBitsToUint(b.xy)), packUint2x32(floatBitsToUint(b.zw)));
}
#else
layout(std430, set = 0, binding = OUT_BINDING) writeonly buffer OutBuf { vec4 outv[]; };
void store_vec4x2(uint i, vec4 a, vec4 b) {
    outv[i] = a;
    outv[i + 1u] = b;
}
#endif

#ifdef EVAL_DIRS
// 16-byte words of an invocation's EVAL_DIRS RGB values for one roughness value.
const uint PAIR_WORDS = 3u * EVAL_DIRS / 4u;

// 16-byte words of one roughness plane of a chunk of dir_count pairs: dir_count rounded up to
// whole invocations (eval::dir_stride; the host skips the padding).
uint plane_words(uint dir_count) {
    return (dir_count + EVAL_DIRS - 1u) / EVAL_DIRS * PAIR_WORDS;
}

// The RGB values of an invocation's EVAL_DIRS pairs for one roughness value, f[3k + c] for pair k,
// as PAIR_WORDS aligned 16-byte words from 16-byte index o (even; EVAL_DIRS is a
// multiple of 8, asserted with eval::DIRS_PER_INVOCATION).
void store_pairs(uint o, float f[3u * EVAL_DIRS]) {
    [[unroll]] for (uint s = 0u; s < PAIR_WORDS; s += 2u) {
        store_vec4x2(o + s, vec4(f[4u * s], f[4u * s + 1u], f[4u * s + 2u], f[4u * s + 3u]),
                     vec4(f[4u * s + 4u], f[4u * s + 5u], f[4u * s + 6u], f[4u * s + 7u]));
    }
}
#endif

#endif
