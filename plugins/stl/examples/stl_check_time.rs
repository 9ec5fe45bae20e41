//! Stage timings of the STL check on an existing file: `stl_check_time FILE.stl`.
use std::time::Instant;
fn main() {
    let p = std::path::PathBuf::from(std::env::args().nth(1).expect("usage: stl_check_time FILE.stl"));
    let t = Instant::now();
    let m = foamexport_stl::check::read_stl(&p).expect("read");
    let t_read = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let f = foamexport_stl::check::figures(&m, false);
    let t_fig = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let si = foamexport_stl::check::self_intersections(&m);
    let t_si = t.elapsed().as_secs_f64();
    println!("{} tris: read {t_read:.2} s, topology {t_fig:.2} s, self-intersection {t_si:.2} s ({si} found), shells {}", f.triangles, f.shells);
}
