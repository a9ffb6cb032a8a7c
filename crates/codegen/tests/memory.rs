//! Dropping compiled code frees it: a `JITModule` that is simply dropped leaks its code pages
//! (about 6 KiB each, rust-notes §3), which a parameter sweep that recompiles would feel.
//! This test is alone in its binary so that no other test moves the process's RSS.

use codegen::{Layout, compile};

/// Resident set size of this process in KiB (Linux), if known.
fn rss_kib() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4)
}

#[test]
fn compiling_again_and_again_does_not_grow_memory() {
    let mut pool = expr::ExprPool::new();
    let e = pool
        .parse("(K*ramp(t, 0.01, 0.05, 0, 0.002)*ssqrt(Ps - Pa) - A*v)*B/V0 + tanh(v)")
        .expect("the expression parses");
    let mut layout = Layout::new();
    let names_ok = layout.time("t").is_ok()
        && layout.states(["Pa", "v"]).is_ok()
        && layout.parameters(["K", "Ps", "A", "B", "V0"]).is_ok();
    assert!(names_ok);
    let run = |n: usize| {
        for _ in 0..n {
            let mut f = compile(&pool, &[(e, 0)], &layout).expect("the expression compiles");
            let mut out = [0.0];
            f.call(0.0, &[1.0, 0.0], &[1.0, 2.0, 0.0, 1.0, 1.0], &[], &mut out)
                .expect("lengths match");
            assert_eq!(out, [0.0]);
        }
    };
    // Warm up allocators and Cranelift's lazily built tables.
    run(100);
    let Some(before) = rss_kib() else { return };
    let n = 1_000;
    run(n);
    let after = rss_kib().unwrap_or(before);
    let growth = after.saturating_sub(before);
    // A leak would be about 6 KiB per module, 6 MB here.
    assert!(growth < 1_500, "RSS grew by {growth} KiB over {n} compiles");
    eprintln!("RSS growth over {n} compiles: {growth} KiB");
}
