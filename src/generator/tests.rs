//! Generator tests.

use super::*;

/// A random packing at sum fraction 0.8 (scaled units, radii uniform in 0.6–1.4, centres
/// uniform in the box): many contacts, far from equilibrium. Shared by the minimiser tests.
pub(super) fn packed(n: usize, seed: u64) -> system::System {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let radii: Vec<f64> = (0..n).map(|_| rng.random_range(0.6..1.4)).collect();
    let vsum: f64 = radii
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
        .sum();
    let edge = (vsum / 0.8).cbrt();
    let pos = (0..n)
        .map(|_| std::array::from_fn(|_| rng.random_range(0.0..edge)))
        .collect();
    system::System::new(pos, radii, edge, crate::contact::ContactSolver::ClosedForm)
}

/// `f` run in a rayon pool of `threads` threads (the determinism tests).
pub(super) fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
#[ignore]
fn bench() {
    let counts: Vec<usize> = std::env::var("BENCH_N")
        .unwrap_or_else(|_| "100,400".into())
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let seeds: Vec<u64> = std::env::var("BENCH_SEEDS")
        .unwrap_or_else(|_| "1".into())
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    let mut o = CompressionOptions::default();
    let env = |k: &str| std::env::var(k).ok().map(|v| v.parse::<f64>().unwrap());
    if let Some(v) = env("BENCH_PRE") {
        o.pre_fraction = v;
    }
    if let Some(v) = env("BENCH_JUMP") {
        o.jump_fraction = v;
    }
    if let Some(v) = env("BENCH_OVERSHOOT") {
        o.first_overshoot = v;
    }
    if let Some(v) = env("BENCH_STEP") {
        o.step = v;
    }
    if let Some(v) = env("BENCH_STEPTOL") {
        o.step_rel_tol = v;
    }
    if std::env::var("BENCH_NOLOCAL").is_ok() {
        o.local_rounds = false;
    }
    if std::env::var("BENCH_NOPRE").is_ok() {
        o.precondition = false;
    }
    if std::env::var("BENCH_NEWTON").is_ok() {
        o.minimiser = Minimiser::NewtonCg;
    }
    if std::env::var("BENCH_TIGHT_NEWTON").is_ok() {
        o.tight_minimiser = Minimiser::NewtonCg;
    }
    if std::env::var("BENCH_FIRE").is_ok() {
        o.minimiser = Minimiser::Fire;
    }
    bench_print(&counts, &seeds, &o);
}

fn small(n: usize, seed: u64) -> GeneratorParams {
    GeneratorParams {
        count: n,
        seed,
        ..Default::default()
    }
}

fn run(p: &GeneratorParams) -> Result<Generated, GenerateError> {
    generate(p, &mut |_| {})
}

fn check_scene(g: &Generated, p: &GeneratorParams) {
    let s = &g.scene;
    s.validate().unwrap();
    assert!(s.periodic_box.is_cube());
    assert_eq!(s.periodic_box.origin, [0.0; 3]);
    assert_eq!(s.spheres.len(), p.count);
    let por = foamexport_measure::measure(s).unwrap().porosity;
    assert!((por - p.porosity).abs() <= p.porosity_tol, "porosity {por}");
    assert_eq!(por, g.report.final_porosity);
    let st = crate::contact::contact_statistics(s, p.surface_tension);
    assert!(st.force_ratio_max < p.max_force_ratio);
    assert!(
        st.unbalanced_force <= FINAL_UNBALANCED_MAX,
        "{}",
        st.unbalanced_force
    );
    assert_eq!(st, g.report.contacts);
    assert_eq!(s.provenance.tool, "foamexport");
    assert_eq!(s.provenance.seed, Some(p.seed));
    for k in [
        "mean_diameter_m",
        "std_diameter_m",
        "distribution",
        "porosity_target",
        "surface_tension_n_per_m",
        "max_force_ratio",
        "iv_factor",
        "count",
    ] {
        assert!(s.provenance.parameters.contains_key(k), "{k}");
    }
}

#[test]
fn compression_reaches_target_small_n() {
    let p = small(30, 3);
    let mut stages = Vec::new();
    let g = generate(&p, &mut |pr| stages.push(pr.stage)).unwrap();
    check_scene(&g, &p);
    assert!(g.report.compression_steps >= 1 && g.report.bisection_iterations >= 1);
    assert_eq!(stages.first(), Some(&Stage::Sizes));
    assert_eq!(stages.last(), Some(&Stage::Done));
    assert!(stages.contains(&Stage::Compression));
    let r = &g.report;
    assert!(r.realised_mean_diameter_m > 0.0 && r.realised_std_diameter_m > 0.0);
    assert!(r.placement_trials >= 30);
    assert!(r.final_box_edge_m < r.initial_box_edge_m);
    // The report serialises.
    let json = serde_json::to_string(r).unwrap();
    assert!(json.contains("\"final_porosity\""));
}

#[test]
fn tiny_counts_and_monodisperse() {
    // Tiny boxes: bubbles overlap their own periodic images. With the paper's cap of 0.1,
    // N = 3 (seed 1) cannot reach porosity 0.80 (a contact reaches 0.12 first, a correct
    // error), so the cap is raised here; N = 1 has only self-image contacts (no net force).
    for n in [1, 2, 3] {
        let mut p = small(n, 1);
        p.max_force_ratio = 1.0;
        let g = run(&p).unwrap_or_else(|e| panic!("N = {n}: {e}"));
        check_scene(&g, &p);
    }
    let p = GeneratorParams {
        count: 20,
        std_diameter: 0.0,
        ..Default::default()
    };
    let g = run(&p).unwrap();
    check_scene(&g, &p);
    assert!(g.scene.spheres.iter().all(|s| s.radius == 200e-6));
    assert!(g.report.realised_std_diameter_m < 1e-15);
}

#[test]
fn force_ratio_cap_is_an_error() {
    let p = GeneratorParams {
        count: 30,
        porosity: 0.95,
        ..Default::default()
    };
    match run(&p) {
        Err(GenerateError::ForceRatioExceeded { ratio, cap, .. }) => {
            assert!(ratio > cap && cap == 0.1)
        }
        other => panic!("{:?}", other.map(|g| g.report)),
    }
}

#[test]
fn impossible_placement_is_an_error() {
    let p = GeneratorParams {
        count: 50,
        iv_factor: 0.5,
        ..Default::default()
    };
    let e = run(&p).unwrap_err();
    assert!(matches!(e, GenerateError::Placement { .. }), "{e}");
    assert!(e.to_string().contains("bubble"), "{e}");
}

#[test]
fn invalid_parameters_are_typed() {
    let cases: Vec<(GeneratorParams, &str)> = vec![
        (small(0, 1), "count"),
        (
            GeneratorParams {
                mean_diameter: -1.0,
                ..Default::default()
            },
            "mean_diameter",
        ),
        (
            GeneratorParams {
                std_diameter: f64::NAN,
                ..Default::default()
            },
            "std_diameter",
        ),
        (
            GeneratorParams {
                porosity: 1.0,
                ..Default::default()
            },
            "porosity",
        ),
        (
            GeneratorParams {
                max_force_ratio: 2.0,
                ..Default::default()
            },
            "max_force_ratio",
        ),
        (
            GeneratorParams {
                iv_factor: 0.0,
                ..Default::default()
            },
            "iv_factor",
        ),
        (
            GeneratorParams {
                surface_tension: 0.0,
                ..Default::default()
            },
            "surface_tension",
        ),
    ];
    for (p, name) in cases {
        match run(&p) {
            Err(GenerateError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: {:?}", other.map(|g| g.report)),
        }
    }
}

#[test]
fn low_porosity_target_without_contacts() {
    // Porosity 0.2 is below the placement density: the box expands, no overlaps.
    let p = GeneratorParams {
        count: 20,
        porosity: 0.2,
        ..Default::default()
    };
    let g = run(&p).unwrap();
    check_scene(&g, &p);
    assert_eq!(g.report.contacts.contacts, 0);
}

#[test]
fn newton_solver_gives_the_same_packing_closely() {
    let mut p = small(30, 2);
    let a = run(&p).unwrap();
    p.contact_solver = crate::contact::ContactSolver::Newton {
        rel_tol: 1e-13,
        max_iter: 100,
    };
    let b = run(&p).unwrap();
    check_scene(&b, &p);
    let d = a
        .scene
        .spheres
        .iter()
        .zip(&b.scene.spheres)
        .map(|(x, y)| x.radius - y.radius)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert_eq!(d, 0.0);
}

#[test]
fn deterministic_across_thread_counts() {
    let p = small(1500, 4);
    let in_pool = |threads: usize| with_threads(threads, || run(&p).unwrap());
    let a = in_pool(1);
    let b = in_pool(2);
    assert_eq!(a.scene.spheres.len(), b.scene.spheres.len());
    for (x, y) in a.scene.spheres.iter().zip(&b.scene.spheres) {
        for k in 0..3 {
            assert_eq!(x.centre[k].to_bits(), y.centre[k].to_bits());
        }
        assert_eq!(x.radius.to_bits(), y.radius.to_bits());
    }
    assert_eq!(
        a.scene.periodic_box.edges[0].to_bits(),
        b.scene.periodic_box.edges[0].to_bits()
    );
    // Same seed, same thread count: identical too; another seed differs.
    let c = run(&small(1500, 5)).unwrap();
    assert_ne!(a.scene.spheres[0].centre, c.scene.spheres[0].centre);
}

/// A scene file (BENCH_SCENE, a foamexport .txt).
fn read_scene(path: &str) -> Scene {
    let reg = crate::registry::Registry::builtin();
    let path = std::path::PathBuf::from(path);
    reg.reader_for(&path)
        .unwrap()
        .read(&path, &Default::default())
        .unwrap()
        .scene
}

/// The System of a scene in scaled units, its box and centres scaled by `squeeze`, in the
/// minimiser's memory order (Z-order; a scene is in size order, whose scattered memory
/// accesses made an evaluation ~4× slower at N = 100 000).
fn system_of(scene: &Scene, squeeze: f64) -> minimise::System {
    let r_mean = scene.spheres.iter().map(|s| s.radius).sum::<f64>() / scene.spheres.len() as f64;
    let edge = scene.periodic_box.edges[0] / r_mean * squeeze;
    let pos: Vec<[f64; 3]> = scene
        .spheres
        .iter()
        .map(|s| s.centre.map(|c| c / r_mean * squeeze))
        .collect();
    let radii: Vec<f64> = scene.spheres.iter().map(|s| s.radius / r_mean).collect();
    let z = order::z_order(&pos, edge);
    minimise::System::new(
        order::permute(&pos, &z),
        order::permute(&radii, &z),
        edge,
        crate::contact::ContactSolver::ClosedForm,
    )
}

/// Time of one force evaluation on a relaxed N = 4 000 packing (for profiling:
/// `cargo test --release --lib eval_timing -- --ignored --nocapture`).
#[test]
#[ignore]
fn eval_timing() {
    let n: usize = std::env::var("BENCH_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(4000);
    // A fixed scene (BENCH_SCENE = a foamexport .txt) keeps A/B timings on the same packing.
    let scene = match std::env::var("BENCH_SCENE") {
        Ok(path) => read_scene(&path),
        Err(_) => run(&small(n, 1)).unwrap().scene,
    };
    let mut sys = system_of(&scene, 1.0);
    let n = sys.pos.len();
    let mut grad = vec![[0.0; 3]; n];
    println!(
        "pairs {} ({:.1} per bubble)",
        sys.pairs.len(),
        sys.pairs.len() as f64 / n as f64
    );
    for wb in [false, true] {
        sys.want_blocks = wb;
        let t = std::time::Instant::now();
        let reps: usize = std::env::var("BENCH_REPS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(300);
        for _ in 0..reps {
            std::hint::black_box(sys.evaluate(&mut grad));
        }
        println!(
            "N {n} blocks {wb}: {:.3} ms per evaluation",
            t.elapsed().as_secs_f64() / reps as f64 * 1e3
        );
    }
}

/// Seeds whose porosity search met a jump of the relaxed porosity across the target (a
/// rearrangement after a trial: at N = 200 seed 591 the state relaxed at φ = 0.8167 had
/// porosity 0.79847, the one after a 0.2 % denser trial 0.80164, and back at φ = 0.8167
/// 0.80013). With the stale bracket kept, false position converged onto a size where no
/// trial could hit the target and stopped at its iteration bound.
#[test]
fn porosity_jumps_across_the_target_are_followed() {
    for (n, seed) in [(200, 591), (50, 162), (50, 552), (200, 103)] {
        let p = small(n, seed);
        let g = run(&p).unwrap_or_else(|e| panic!("N {n} seed {seed}: {e}"));
        check_scene(&g, &p);
    }
}

/// Below jamming (porosity 0.65) a few contacts may be left at the rounding level of the
/// positions (δ/R̄ ~ 1e-13): the relative unbalance is then ~1 while every net force is
/// ~1e-14 of 2πσR; such a scene is in equilibrium, not an error.
#[test]
fn unjammed_targets_are_in_equilibrium() {
    for seed in [8, 85, 88] {
        let p = GeneratorParams {
            porosity: 0.65,
            ..small(100, seed)
        };
        let g = run(&p).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!((g.report.final_porosity - 0.65).abs() <= p.porosity_tol);
    }
}

/// Cost of the loose relaxation per force evaluation, A/B within one process: the same
/// quenched random packing (`packed`, N = `BENCH_N`, default 20 000) relaxed by `BENCH_ITERS`
/// (default 300) global L-BFGS iterations (memory 3) under each list configuration
/// `BENCH_LISTS` (comma-separated `skin:partial`, e.g. `0.5:0,0.5:1,0.3:1`), the
/// configurations alternated `BENCH_REPS` (default 3) times so that the machine's drift
/// falls on all alike: `cargo test --release --lib loose_cost -- --ignored --nocapture`.
#[test]
#[ignore]
fn loose_cost() {
    let var = |k: &str, d: &str| std::env::var(k).unwrap_or_else(|_| d.into());
    let n: usize = var("BENCH_N", "20000").parse().unwrap();
    let iters: usize = var("BENCH_ITERS", "300").parse().unwrap();
    let reps: usize = var("BENCH_REPS", "3").parse().unwrap();
    let lists: Vec<(f64, bool)> = var("BENCH_LISTS", "0.5:0,0.5:1")
        .split(',')
        .map(|c| {
            let (s, p) = c.split_once(':').unwrap();
            (s.parse().unwrap(), p == "1")
        })
        .collect();
    // A relaxed scene (BENCH_SCENE = a foamexport .txt) squeezed by BENCH_SQUEEZE (edge
    // factor, default 0.998) relaxes like the tail of the loose phase: elastic, with
    // avalanches; without one, a random packing at sum fraction 0.8 (a hard quench).
    let start = match std::env::var("BENCH_SCENE") {
        Ok(path) => system_of(&read_scene(&path), var("BENCH_SQUEEZE", "0.998").parse().unwrap()),
        Err(_) => packed(n, 1),
    };
    let o = minimise::MinOptions {
        rel_tol: 1e-12,
        abs_tol: 0.0,
        max_iter: iters,
        precondition: false,
        memory: 3,
        ..Default::default()
    };
    let mut secs = vec![Vec::new(); lists.len()];
    for _ in 0..reps {
        for (k, &(skin, partial)) in lists.iter().enumerate() {
            let mut sys =
                minimise::System::new(start.pos.clone(), start.radii.clone(), start.edge, start.solver);
            sys.skin = skin;
            sys.set_partial_repairs(partial);
            let t = std::time::Instant::now();
            let r = minimise::lbfgs(&mut sys, &o);
            let s = t.elapsed().as_secs_f64();
            secs[k].push(s / sys.evaluations as f64);
            println!(
                "skin {skin} partial {partial}: {:.2} s, {} iterations, {} evaluations ({:.3} ms each), {} rebuilds, {} refreshes ({} bubbles), energy {:.6e}",
                s,
                r.iterations,
                sys.evaluations,
                s / sys.evaluations as f64 * 1e3,
                sys.rebuilds,
                sys.refreshes,
                sys.refreshed_bubbles,
                r.last.energy
            );
        }
    }
    for (k, &(skin, partial)) in lists.iter().enumerate() {
        let mut v = secs[k].clone();
        v.sort_by(f64::total_cmp);
        println!(
            "skin {skin} partial {partial}: median {:.3} ms per evaluation",
            v[v.len() / 2] * 1e3
        );
    }
}
