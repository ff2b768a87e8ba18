// variant-of: chain.comp STRIDE8
// The chain's pass for outputs 8 input texels apart (chain.comp).
