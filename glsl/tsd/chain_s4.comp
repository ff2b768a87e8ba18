// variant-of: chain.comp STRIDE4
// The chain's pass for outputs 4 input texels apart (chain.comp).
