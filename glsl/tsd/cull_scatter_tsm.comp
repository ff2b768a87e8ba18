// variant-of: cull_scatter.comp TSM
// The cells of the back points the translucency term reads for the seen points.
