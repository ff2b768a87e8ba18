// variant-of: chain.comp STRIDE2
// The chain's pass for outputs 2 input texels apart (chain.comp).
