// The 16-byte output store of the evaluation kernel and the write probe, binding 3 of eval.comp
// (OUT_BINDING overrides it). The host picks the form per device (eval::OutputStores):
//   default: one vec4 store: the usual coalesced store on GPUs and on Mesa 22's llvmpipe;
//   STORE_PAIRS64: the same 16 bytes as two 64-bit words. Mesa 25's llvmpipe compiles each
//     stored component into a bounds-checked scalar store per lane, so two 64-bit components
//     cost about half of four 32-bit ones (benches/NOTES.md, attempt 24). Bits are kept exactly.
#ifndef STORE_GLSL
#define STORE_GLSL

#ifndef OUT_BINDING
#define OUT_BINDING 3
#endif

#ifdef STORE_PAIRS64
#extension GL_ARB_gpu_shader_int64 : require
layout(std430, set = 0, binding = OUT_BINDING) writeonly buffer OutBuf { u64vec2 outq[]; };
void store_vec4(uint i, vec4 v) {
    outq[i] = u64vec2(packUint2x32(floatBitsToUint(v.xy)), packUint2x32(floatBitsToUint(v.zw)));
}
#else
layout(std430, set = 0, binding = OUT_BINDING) writeonly buffer OutBuf { vec4 outv[]; };
void store_vec4(uint i, vec4 v) {
    outv[i] = v;
}
#endif

#ifdef EVAL_DIRS
// The RGB values of an invocation's EVAL_DIRS pairs for one roughness value, f[3k + c] for pair k,
// as 3 · EVAL_DIRS / 4 aligned 16-byte stores from 16-byte index o.
void store_pairs(uint o, float f[3u * EVAL_DIRS]) {
    [[unroll]] for (uint s = 0u; s < 3u * EVAL_DIRS / 4u; ++s) {
        store_vec4(o + s, vec4(f[4u * s], f[4u * s + 1u], f[4u * s + 2u], f[4u * s + 3u]));
    }
}
#endif

#endif
