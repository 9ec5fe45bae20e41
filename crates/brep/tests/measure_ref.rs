//! Cross-check against the independent exact measures of `foamexport-measure`.
mod common;
use common::*;

#[test]
fn volume_and_area_match_foamexport_measure() {
    let mut worst: f64 = 0.0;
    for (seed, n) in [(1u64, 20usize), (2, 50), (3, 100)] {
        let rm = (0.9 * 3.0 / (4.0 * std::f64::consts::PI * n as f64)).cbrt();
        let s = random_scene(n, 1.0, 0.8 * rm, 1.2 * rm, 0.3, seed);
        let c = build_checked(&s).check();
        let m = foamexport_measure::measure(&s).expect("measure");
        let e = ((c.fluid_volume - m.union_volume) / m.union_volume).abs();
        worst = worst.max(e);
        assert!(
            e < 1e-9,
            "seed {seed}: brep {} measure {}",
            c.fluid_volume,
            m.union_volume
        );
        let area = c.interface_area;
        let ea = ((area - m.interface_area) / m.interface_area).abs();
        worst = worst.max(ea);
        assert!(
            ea < 1e-9,
            "seed {seed}: brep area {area} measure {}",
            m.interface_area
        );
    }
    eprintln!("max relative volume difference vs foamexport-measure: {worst:e}");
}
