//! The dictionaries of the case, as text. Every length here is in the **case unit,
//! millimetres** (`[0, L]³` with `L` in mm); velocities mm/s, accelerations mm/s², kinematic
//! viscosity mm²/s.

use std::fmt::Write as _;

/// What the dictionaries need, in case units (mm).
#[derive(Debug, Clone)]
pub struct CaseGeometry {
    /// Box edges, mm.
    pub edges_mm: [f64; 3],
    /// Background cells per edge.
    pub cells: [usize; 3],
    /// A point inside the fluid, mm.
    pub location_mm: [f64; 3],
    /// Kinematic viscosity, mm²/s.
    pub nu_mm2_s: f64,
    /// Body force per unit mass along +x, mm/s².
    pub force_mm_s2: f64,
    /// Largest number of SIMPLE iterations.
    pub iterations: usize,
}

fn header(class: &str, object: &str, location: &str) -> String {
    format!(
        "/*--------------------------------*- C++ -*----------------------------------*\\\n\
         | Written by foamexport (plugins/openfoam). Length unit of this case: mm.     |\n\
         \\*---------------------------------------------------------------------------*/\n\
         FoamFile\n{{\n    version     2.0;\n    format      ascii;\n    class       {class};\n    location    \"{location}\";\n    object      {object};\n}}\n\n"
    )
}

/// Shortest round-trip text of a number (OpenFOAM reads Rust's `{:?}`/`{:e}` forms).
fn num(x: f64) -> String {
    let s = format!("{x}");
    if s.len() > 18 {
        format!("{x:e}")
    } else {
        s
    }
}

/// The eight vertices of the box `[0, L]` in blockMesh order (mm).
pub fn box_vertices(edges_mm: [f64; 3]) -> [[f64; 3]; 8] {
    let [x, y, z] = edges_mm;
    [
        [0.0, 0.0, 0.0],
        [x, 0.0, 0.0],
        [x, y, 0.0],
        [0.0, y, 0.0],
        [0.0, 0.0, z],
        [x, 0.0, z],
        [x, y, z],
        [0.0, y, z],
    ]
}

/// `system/blockMeshDict`: one hex block on `[0, L]³` (mm, `scale 1`) with three `cyclic`
/// patch pairs (no AMI: the background mesh is conformal across each pair).
pub fn block_mesh_dict(g: &CaseGeometry) -> String {
    let mut s = header("dictionary", "blockMeshDict", "system");
    s.push_str("scale 1; // the case is in mm\n\nvertices\n(\n");
    for v in box_vertices(g.edges_mm) {
        let _ = writeln!(s, "    ({} {} {})", num(v[0]), num(v[1]), num(v[2]));
    }
    let [nx, ny, nz] = g.cells;
    let _ = write!(
        s,
        ");\n\nblocks\n(\n    hex (0 1 2 3 4 5 6 7) ({nx} {ny} {nz}) simpleGrading (1 1 1)\n);\n\nedges ();\n\nboundary\n(\n"
    );
    let patches = [
        ("xmin", "xmax", "(0 4 7 3)"),
        ("xmax", "xmin", "(1 2 6 5)"),
        ("ymin", "ymax", "(0 1 5 4)"),
        ("ymax", "ymin", "(3 7 6 2)"),
        ("zmin", "zmax", "(0 3 2 1)"),
        ("zmax", "zmin", "(4 5 6 7)"),
    ];
    for (name, nb, face) in patches {
        let _ = writeln!(
            s,
            "    {name}\n    {{\n        type            cyclic;\n        neighbourPatch  {nb};\n        faces           ({face});\n    }}"
        );
    }
    s.push_str(");\n\nmergePatchPairs ();\n");
    s
}

/// `system/surfaceFeatureExtractDict` (v1912 syntax): edges of `fluid.stl` sharper than 30°
/// (the intersection circles of the spheres; the facets of one polyhedral sphere meet at
/// about 11° at 32 segments and are not features).
pub fn surface_feature_extract_dict() -> String {
    let mut s = header("dictionary", "surfaceFeatureExtractDict", "system");
    s.push_str(
        "fluid.stl\n{\n    extractionMethod    extractFromSurface;\n    extractFromSurfaceCoeffs\n    {\n        includedAngle   150;\n    }\n    subsetFeatures\n    {\n        nonManifoldEdges    no;\n        openEdges           yes;\n    }\n    writeObj            no;\n}\n",
    );
    s
}

/// `system/snappyHexMeshDict`: castellate + snap, no layers, no refinement beyond the
/// background mesh (level 0), features from `fluid.eMesh`.
pub fn snappy_hex_mesh_dict(g: &CaseGeometry) -> String {
    let mut s = header("dictionary", "snappyHexMeshDict", "system");
    let [x, y, z] = g.location_mm;
    let _ = write!(
        s,
        r#"castellatedMesh true;
snap            true;
addLayers       false;

geometry
{{
    fluid.stl
    {{
        type triSurfaceMesh;
        name bubbles;
    }}
}}

castellatedMeshControls
{{
    maxLocalCells       20000000;
    maxGlobalCells      100000000;
    minRefinementCells  0;
    maxLoadUnbalance    0.10;
    nCellsBetweenLevels 3;
    features
    (
        {{
            file "fluid.eMesh";
            level 0;
        }}
    );
    refinementSurfaces
    {{
        bubbles
        {{
            level (0 0);
            patchInfo {{ type wall; }}
        }}
    }}
    resolveFeatureAngle 30;
    refinementRegions {{}}
    // Inside a bubble, more than one background cell from every sphere surface and off
    // every background face and edge: chosen and checked by foamexport (foamexport.json).
    locationInMesh ({} {} {});
    allowFreeStandingZoneFaces true;
}}

snapControls
{{
    nSmoothPatch    3;
    tolerance       2.0;
    nSolveIter      50;
    nRelaxIter      5;
    nFeatureSnapIter 10;
    implicitFeatureSnap false;
    explicitFeatureSnap true;
    multiRegionFeatureSnap false;
}}

addLayersControls
{{
    relativeSizes       true;
    layers              {{}}
    expansionRatio      1.0;
    finalLayerThickness 0.3;
    minThickness        0.1;
    nGrow               0;
    featureAngle        60;
    nRelaxIter          3;
    nSmoothSurfaceNormals 1;
    nSmoothNormals      3;
    nSmoothThickness    10;
    maxFaceThicknessRatio 0.5;
    maxThicknessToMedialRatio 0.3;
    minMedianAxisAngle  90;
    nBufferCellsNoExtrude 0;
    nLayerIter          50;
}}

meshQualityControls
{{
    #include "meshQualityDict"
}}

mergeTolerance 1e-6;
"#,
        num(x),
        num(y),
        num(z)
    );
    s
}

/// `system/meshQualityDict`. `minVol 1e-13` is absolute (case units³): fine in mm, every
/// cell fails it in metres.
pub fn mesh_quality_dict() -> String {
    let mut s = header("dictionary", "meshQualityDict", "system");
    s.push_str(
        "maxNonOrtho 65;\nmaxBoundarySkewness 20;\nmaxInternalSkewness 4;\nmaxConcave 80;\nminVol 1e-13;\nminTetQuality 1e-15;\nminArea -1;\nminTwist 0.02;\nminDeterminant 0.001;\nminFaceWeight 0.05;\nminVolRatio 0.01;\nminTriangleTwist -1;\nnSmoothScale 4;\nerrorReduction 0.75;\nrelaxed\n{\n    maxNonOrtho 75;\n}\n",
    );
    s
}

/// `system/controlDict`: simpleFoam, and the two monitors `volIntegrateU` (∫U dV over the
/// fluid, mm⁴/s) and `fluxXmin` (Σ φ over the `xmin` cyclic patch, mm³/s, outward normal −x).
pub fn control_dict(g: &CaseGeometry) -> String {
    let mut s = header("dictionary", "controlDict", "system");
    let _ = write!(
        s,
        r#"application     simpleFoam;
startFrom       latestTime;
startTime       0;
stopAt          endTime;
endTime         {it};
deltaT          1;
writeControl    timeStep;
writeInterval   {it};
purgeWrite      0;
writeFormat     ascii;
writePrecision  12;
writeCompression off;
timeFormat      general;
timePrecision   8;
runTimeModifiable true;

functions
{{
    // ∫ U dV over the fluid (mm⁴/s); U_darcy = this / L³ (foamexport permeability).
    volIntegrateU
    {{
        type            volFieldValue;
        libs            ("libfieldFunctionObjects.so");
        writeControl    timeStep;
        writeInterval   1;
        log             false;
        writeFields     false;
        regionType      all;
        operation       volIntegrate;
        fields          (U);
    }}
    // Volume flux through the cross-section x = 0 (the xmin cyclic patch), mm³/s; its
    // outward normal is −x, so the flow rate along +x is minus this sum.
    fluxXmin
    {{
        type            surfaceFieldValue;
        libs            ("libfieldFunctionObjects.so");
        writeControl    timeStep;
        writeInterval   1;
        log             false;
        writeFields     false;
        regionType      patch;
        name            xmin;
        operation       sum;
        fields          (phi);
    }}
}}
"#,
        it = g.iterations
    );
    s
}

/// `system/fvSchemes` (steady, laminar; limited corrections for the snapped cells).
pub fn fv_schemes() -> String {
    let mut s = header("dictionary", "fvSchemes", "system");
    s.push_str(
        "ddtSchemes { default steadyState; }\n\ngradSchemes { default Gauss linear; }\n\ndivSchemes\n{\n    default none;\n    div(phi,U) bounded Gauss linearUpwind grad(U);\n    div((nuEff*dev2(T(grad(U))))) Gauss linear;\n}\n\nlaplacianSchemes { default Gauss linear limited corrected 0.5; }\n\ninterpolationSchemes { default linear; }\n\nsnGradSchemes { default limited corrected 0.5; }\n",
    );
    s
}

/// `system/fvSolution`: SIMPLEC, `pRefCell 0` (the pressure of a fully periodic domain is
/// defined up to a constant), residual control.
pub fn fv_solution() -> String {
    let mut s = header("dictionary", "fvSolution", "system");
    s.push_str(
        r#"solvers
{
    p
    {
        solver          GAMG;
        smoother        GaussSeidel;
        tolerance       1e-9;
        relTol          0.01;
    }
    U
    {
        solver          smoothSolver;
        smoother        symGaussSeidel;
        tolerance       1e-10;
        relTol          0.1;
    }
}

SIMPLE
{
    nNonOrthogonalCorrectors 1;
    consistent      yes;
    pRefCell        0;
    pRefValue       0;
    residualControl
    {
        p               1e-5;
        U               1e-6;
    }
}

relaxationFactors
{
    fields
    {
        p               1;
    }
    equations
    {
        U               0.9;
    }
}
"#,
    );
    s
}

/// `system/decomposeParDict`: `simple` (Debian's build has no scotch), slabs along z so the
/// `xmin` flux monitor is summed over processors by the function object.
pub fn decompose_par_dict(n: usize) -> String {
    let mut s = header("dictionary", "decomposeParDict", "system");
    let _ = write!(
        s,
        "numberOfSubdomains {n};\nmethod          simple;\nsimpleCoeffs\n{{\n    n       (1 1 {n});\n    delta   0.001;\n}}\n"
    );
    s
}

/// `constant/transportProperties`: Newtonian, ν in mm²/s.
pub fn transport_properties(g: &CaseGeometry) -> String {
    let mut s = header("dictionary", "transportProperties", "constant");
    let _ = write!(
        s,
        "transportModel  Newtonian;\n// kinematic viscosity, mm^2/s (the case unit is mm)\nnu              [0 2 -1 0 0 0 0] {};\n",
        num(g.nu_mm2_s)
    );
    s
}

/// `constant/turbulenceProperties`: laminar.
pub fn turbulence_properties() -> String {
    let mut s = header("dictionary", "turbulenceProperties", "constant");
    s.push_str("simulationType  laminar;\n");
    s
}

/// `constant/fvOptions`: the uniform body force per unit mass along +x (mm/s²),
/// `vectorSemiImplicitSource` with `volumeMode specific` (v1912 syntax).
pub fn fv_options(g: &CaseGeometry) -> String {
    let mut s = header("dictionary", "fvOptions", "constant");
    let _ = write!(
        s,
        r#"bodyForce
{{
    type            vectorSemiImplicitSource;
    active          yes;
    vectorSemiImplicitSourceCoeffs
    {{
        selectionMode   all;
        volumeMode      specific;
        // body force per unit mass along +x, mm/s^2 (the case unit is mm)
        injectionRateSuSp
        {{
            U           (({} 0 0) 0);
        }}
    }}
}}
"#,
        num(g.force_mm_s2)
    );
    s
}

/// `0/U`: at rest; cyclic sides, no-slip bubble walls.
pub fn field_u() -> String {
    let mut s = header("volVectorField", "U", "0");
    s.push_str("dimensions      [0 1 -1 0 0 0 0];\n\ninternalField   uniform (0 0 0);\n\nboundaryField\n{\n");
    s.push_str(&cyclic_entries());
    s.push_str("    \".*\"\n    {\n        type            noSlip;\n    }\n}\n");
    s
}

/// `0/p` (kinematic, mm²/s²): cyclic sides, zero gradient on the walls.
pub fn field_p() -> String {
    let mut s = header("volScalarField", "p", "0");
    s.push_str("dimensions      [0 2 -2 0 0 0 0];\n\ninternalField   uniform 0;\n\nboundaryField\n{\n");
    s.push_str(&cyclic_entries());
    s.push_str("    \".*\"\n    {\n        type            zeroGradient;\n    }\n}\n");
    s
}

fn cyclic_entries() -> String {
    let mut s = String::new();
    for p in ["xmin", "xmax", "ymin", "ymax", "zmin", "zmax"] {
        let _ = writeln!(s, "    {p}\n    {{\n        type            cyclic;\n    }}");
    }
    s
}

/// The shell fragment of every run script: OpenFOAM's environment (its `etc/bashrc` sourced from
/// a function with no positional arguments, which it would evaluate), simpleFoam on PATH, and
/// Open MPI allowed to start as root.
pub const OPENFOAM_ENV: &str = r#"# OpenFOAM's etc/bashrc evaluates positional arguments: source it from a function with none.
source_openfoam() {
    set --
    local f
    for f in "${FOAM_BASHRC:-}" /usr/share/openfoam/etc/bashrc /usr/lib/openfoam/openfoam*/etc/bashrc /opt/openfoam*/etc/bashrc /usr/lib/openfoam/openfoam/etc/bashrc; do
        if [ -n "$f" ] && [ -f "$f" ]; then
            # Debian's v1912 bashrc complains about helper scripts it does not ship; the
            # environment it sets is complete. Its messages go to log.bashrc.
            . "$f" > log.bashrc 2>&1
            return 0
        fi
    done
    return 1
}
if [ -z "${WM_PROJECT_DIR:-}" ]; then
    source_openfoam || { echo "OpenFOAM not found: set FOAM_BASHRC to its etc/bashrc" >&2; exit 1; }
fi
command -v simpleFoam >/dev/null 2>&1 || { echo "simpleFoam not on PATH" >&2; exit 1; }
# Open MPI refuses to start as root (containers, CI) unless told it may.
if [ "$(id -u)" = 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
"#;

/// `Allrun`: sources OpenFOAM's `etc/bashrc` (in a function, with no positional arguments in
/// scope) if the tools are not on PATH, meshes serially and runs simpleFoam serially or, with
/// `-np N`, in parallel (`simple` decomposition).
pub fn allrun() -> String {
    [
        r#"#!/usr/bin/env bash
# Written by foamexport (plugins/openfoam). Usage: ./Allrun [-np N]
# Meshes (blockMesh, surfaceFeatureExtract, snappyHexMesh, checkMesh) and runs simpleFoam.
# The case unit is mm. Afterwards: foamexport permeability .
cd "${0%/*}" || exit 1
np=1
while [ $# -gt 0 ]; do
    case "$1" in
        -np) np="$2"; shift 2 ;;
        *) echo "usage: ./Allrun [-np N]" >&2; exit 2 ;;
    esac
done
case "$np" in ''|*[!0-9]*|0) echo "Allrun: -np needs a positive integer" >&2; exit 2 ;; esac

"#,
        OPENFOAM_ENV,
        r#"
run() {
    local name="$1"; shift
    echo "Allrun: $name"
    "$@" > "log.$name" 2>&1 || { echo "Allrun: $name failed, see log.$name" >&2; exit 1; }
}

run blockMesh blockMesh
run surfaceFeatureExtract surfaceFeatureExtract
run snappyHexMesh snappyHexMesh -overwrite
run checkMesh checkMesh
if ! grep -q "Coupled point location match" log.checkMesh; then
    echo "Allrun: checkMesh did not confirm that the coupled (cyclic) points match, see log.checkMesh" >&2
    exit 1
fi
if [ "$np" -gt 1 ]; then
    sed -i "s/^numberOfSubdomains.*/numberOfSubdomains $np;/; s/n       (1 1 [0-9]*);/n       (1 1 $np);/" system/decomposeParDict
    run decomposePar decomposePar -force
    echo "Allrun: simpleFoam on $np processes"
    mpirun -np "$np" simpleFoam -parallel > log.simpleFoam 2>&1 || { echo "Allrun: simpleFoam failed, see log.simpleFoam" >&2; exit 1; }
    run reconstructPar reconstructPar -latestTime
else
    run simpleFoam simpleFoam
fi
echo "Allrun: done; now run: foamexport permeability ${PWD}"
"#,
    ]
    .concat()
}

/// `Allclean`: removes everything `Allrun` made, keeps what foamexport wrote.
pub fn allclean() -> String {
    r#"#!/usr/bin/env bash
# Written by foamexport (plugins/openfoam): back to the exported state.
cd "${0%/*}" || exit 1
rm -rf log.* postProcessing processor* constant/polyMesh constant/extendedFeatureEdgeMesh \
    constant/triSurface/fluid.eMesh
for d in [0-9]*; do
    [ "$d" = "0" ] || rm -rf "$d"
done
rm -f 0/cellLevel 0/pointLevel 0/nSurfaceLayers 0/thickness 0/thicknessFraction
"#
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom() -> CaseGeometry {
        CaseGeometry {
            edges_mm: [1.25, 1.5, 2.0],
            cells: [10, 12, 16],
            location_mm: [0.3, 0.4, 0.5],
            nu_mm2_s: 1.0,
            force_mm_s2: 50.0,
            iterations: 1000,
        }
    }

    #[test]
    fn block_mesh_vertices_are_the_box_in_mm() {
        let d = block_mesh_dict(&geom());
        let v: Vec<[f64; 3]> = d
            .lines()
            .filter(|l| l.trim_start().starts_with('(') && l.matches(' ').count() >= 2)
            .filter_map(|l| {
                let t = l.trim().trim_start_matches('(').trim_end_matches(')');
                let p: Vec<f64> = t.split_whitespace().filter_map(|x| x.parse().ok()).collect();
                (p.len() == 3).then(|| [p[0], p[1], p[2]])
            })
            .take(8)
            .collect();
        assert_eq!(v.len(), 8, "{d}");
        for (a, b) in v.iter().zip(box_vertices([1.25, 1.5, 2.0])) {
            assert_eq!(*a, b);
        }
        assert!(d.contains("(10 12 16)"));
        assert_eq!(d.matches("type            cyclic;").count(), 6);
        assert!(!d.contains("AMI"));
        assert!(d.contains("scale 1;"));
    }

    #[test]
    fn cyclic_faces_point_outwards() {
        // Right-hand normal of each boundary face must point out of the box.
        let v = box_vertices([1.0, 1.0, 1.0]);
        let faces = [
            ([0, 4, 7, 3], [-1.0, 0.0, 0.0]),
            ([1, 2, 6, 5], [1.0, 0.0, 0.0]),
            ([0, 1, 5, 4], [0.0, -1.0, 0.0]),
            ([3, 7, 6, 2], [0.0, 1.0, 0.0]),
            ([0, 3, 2, 1], [0.0, 0.0, -1.0]),
            ([4, 5, 6, 7], [0.0, 0.0, 1.0]),
        ];
        for (f, n) in faces {
            let (a, b, c) = (v[f[0]], v[f[1]], v[f[2]]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let w = [c[0] - b[0], c[1] - b[1], c[2] - b[2]];
            let x = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            assert!(x[0] * n[0] + x[1] * n[1] + x[2] * n[2] > 0.0, "{f:?}");
        }
    }

    #[test]
    fn body_force_and_location_are_written() {
        let g = geom();
        assert!(fv_options(&g).contains("U           ((50 0 0) 0);"));
        assert!(fv_options(&g).contains("volumeMode      specific;"));
        assert!(snappy_hex_mesh_dict(&g).contains("locationInMesh (0.3 0.4 0.5);"));
        assert!(snappy_hex_mesh_dict(&g).contains("addLayers       false;"));
        assert!(fv_solution().contains("pRefCell        0;"));
        assert!(decompose_par_dict(2).contains("method          simple;"));
        assert!(allrun().contains("set --"));
    }
}
