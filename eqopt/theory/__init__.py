"""The paper's theory for any slope-dependent load (critical roots, stripes,
relevant roots, the Theorem's critical length, Corollaries 1-3, exact ranges,
limiting geometries, Table 1) and a reference smooth solver of the ODEs.

Filled in by the theory module work (issue 2)."""
