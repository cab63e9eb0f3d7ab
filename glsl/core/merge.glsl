// The weights of a merge of interleaved direction sets, shared by reconstruct.comp (the tent
// over the neighbourhood) and gather.comp's BLOCK_MERGE (the 2 x 2 block before an upsample):
// a neighbour counts where it lies on the pixel's surface and, with normals, faces its way.

// The plane ramp of a neighbour at view-space offset d from the pixel (unit normal n; 0: none)
// whose plane tolerance is `tolerance`: 1 on the pixel's tangent plane, 0 a tolerance off it
// (without normals the plane z = const).
float plane_agreement(vec3 d, vec3 n, float tolerance) {
#if NORMALS == 0
    return max(0.0, 1.0 - abs(d.z) / tolerance);
#else
    return max(0.0, 1.0 - abs(dot(d, n)) / tolerance);
#endif
}

// The normal ramp between the unit normals of a neighbour and the pixel.
float normal_agreement(vec3 neighbour, vec3 n) {
    return smoothstep(MERGE_NORMAL_LO, MERGE_NORMAL_HI, dot(neighbour, n));
}

// How much of the same-surface merge a pixel keeps, from its adjacent neighbours' agreeing
// weight: a pixel (in part) alone on its surface, a face one pixel wide seen edge-on, would keep
// its one set's angular noise, so below MERGE_ALONE it blends in the neighbours its depth
// continues to.
float joined_share(float beside) { return clamp(beside / MERGE_ALONE, 0.0, 1.0); }
