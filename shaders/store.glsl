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

// OUT_DECL(N, B): an output block at binding B and its 32-byte store store_vec4x2##N(i, a, b) of
// the 16-byte words i and i + 1 (i even). N = _0 at OUT_BINDING; _1, _2, _3 at bindings 5, 6, 7
// are the further parts of an in-place output (OUT_PARTS, eval::in_place_parts).
#ifdef STORE_PAIRS64
#extension GL_ARB_gpu_shader_int64 : require
#define OUT_DECL(N, B)                                                                             \
    layout(std430, set = 0, binding = B) writeonly buffer OutBuf##N { u64vec4 outq##N[]; };         \
    void store_vec4x2##N(uint i, vec4 a, vec4 b) {                                                  \
        outq##N[i >> 1u] =                                                                          \
            u64vec4(packUint2x32(floatBitsToUint(a.xy)), packUint2x32(floatBitsToUint(a.zw)),       \
                    packUint2x32(floatBitsToUint(b.xy)), packUint2x32(floatBitsToUint(b.zw)));      \
    }
#else
#define OUT_DECL(N, B)                                                                             \
    layout(std430, set = 0, binding = B) writeonly buffer OutBuf##N { vec4 outv##N[]; };            \
    void store_vec4x2##N(uint i, vec4 a, vec4 b) {                                                  \
        outv##N[i] = a;                                                                             \
        outv##N[i + 1u] = b;                                                                        \
    }
#endif
OUT_DECL(_0, OUT_BINDING)
#define store_vec4x2 store_vec4x2_0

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
#define STORE_PAIRS_DECL(N)                                                                        \
    void store_pairs##N(uint o, float f[3u * EVAL_DIRS]) {                                          \
        [[unroll]] for (uint s = 0u; s < PAIR_WORDS; s += 2u) {                                     \
            store_vec4x2##N(o + s, vec4(f[4u * s], f[4u * s + 1u], f[4u * s + 2u], f[4u * s + 3u]), \
                            vec4(f[4u * s + 4u], f[4u * s + 5u], f[4u * s + 6u], f[4u * s + 7u])); \
        }                                                                                           \
    }
STORE_PAIRS_DECL(_0)
#define store_pairs store_pairs_0
#if defined(OUT_PARTS) && OUT_PARTS > 1
OUT_DECL(_1, 5)
STORE_PAIRS_DECL(_1)
#endif
#if defined(OUT_PARTS) && OUT_PARTS > 2
OUT_DECL(_2, 6)
STORE_PAIRS_DECL(_2)
#endif
#if defined(OUT_PARTS) && OUT_PARTS > 3
OUT_DECL(_3, 7)
STORE_PAIRS_DECL(_3)
#endif
#endif

#endif
