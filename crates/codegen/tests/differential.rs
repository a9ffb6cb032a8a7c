//! Differential test: on random expression DAGs, the JIT, the reference interpreter and
//! `expr::Evaluator` agree bit for bit (two NaNs agree whatever their payload).
//!
//! Every operator and built-in function appears, tables and their slopes included, with edge
//! values (±0, ±1, huge, tiny, subnormal, ±∞, NaN) as constants and as inputs. Seeded, so a
//! failure prints a case that reproduces.
//!
//! No exception is needed for libm: the JIT calls `exp`, `ln`, `sin`, `cos`, `tan`, `tanh`,
//! `atan2` and `pow` through wrappers of the same `f64` methods the interpreter and `expr` call,
//! so the "within 1 ulp" allowance of the issue is never used.
//!
//! Cost: each shard compiles its expressions in modules of [`PER_MODULE`] expressions (several
//! functions per module), so the 10⁵ expressions take a few seconds even in the dev profile.

use codegen::{Args, Backend, CompileConfig, FunctionId, Layout, Program, ProgramBuilder};
use expr::{BinaryOp, CmpOp, Evaluator, ExprId, ExprPool, Func, Node};

/// Expressions in the whole test (over all shards).
const EXPRESSIONS: usize = 100_000;
/// Shards, run as separate tests so the harness spreads them over the cores.
const SHARDS: usize = 4;
/// Expressions per compiled module.
const PER_MODULE: usize = 1_000;
/// Expressions per compiled function.
const PER_FUNCTION: usize = 100;
/// Input points each expression is evaluated at.
const POINTS: usize = 4;

/// A small, seeded generator (SplitMix64): the test needs no dependency for its randomness.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }

    /// An edge value, an ordinary number, or (rarely) arbitrary bits.
    fn value(&mut self) -> f64 {
        const EDGES: [f64; 26] = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            -2.5,
            2.0,
            3.0,
            0.1,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN,
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1e-310,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            std::f64::consts::PI,
            1e-3,
            5.0,
            -1e3,
        ];
        match self.below(10) {
            0..=4 => EDGES[self.below(EDGES.len())],
            5..=8 => (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 20.0 - 10.0,
            _ => f64::from_bits(self.next()),
        }
    }
}

/// The variables every expression may read, and their slots.
const VARIABLES: [&str; 6] = ["t", "a", "b", "c", "d", "w"];

fn layout() -> Layout {
    let mut layout = Layout::new();
    let ok = layout.time("t").is_ok()
        && layout.states(["a", "b"]).is_ok()
        && layout.parameters(["c", "d"]).is_ok()
        && layout.unknown("w").is_ok();
    assert!(ok, "the test layout has distinct names");
    layout
}

fn new_pool() -> ExprPool {
    let mut pool = ExprPool::new();
    let tables = [
        ("cd", vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 3.0]),
        (
            "area",
            vec![-1e3, 0.0, 1e-3, 5.0],
            vec![4.0, -1.0, 1e-9, 7.5],
        ),
    ];
    for (name, xs, ys) in tables {
        pool.define_table(name, xs, ys)
            .expect("the test tables are valid");
    }
    pool
}

/// A random DAG of up to ten operations over a few leaves; operands are drawn from every
/// earlier node of the same expression, so subexpressions are shared.
fn expression(rng: &mut Rng, pool: &mut ExprPool) -> ExprId {
    let mut nodes: Vec<ExprId> = Vec::new();
    for _ in 0..1 + rng.below(3) {
        let leaf = if rng.chance(60) {
            pool.var(VARIABLES[rng.below(VARIABLES.len())])
        } else {
            pool.num(rng.value())
        };
        nodes.push(leaf);
    }
    for _ in 0..1 + rng.below(10) {
        let node = operation(rng, pool, &nodes);
        nodes.push(node);
    }
    nodes[nodes.len() - 1]
}

/// An operand: usually a recent node, sometimes any earlier node or a fresh constant.
fn pick(rng: &mut Rng, pool: &mut ExprPool, nodes: &[ExprId]) -> ExprId {
    // Prefer recent nodes, so expressions get deep as well as wide.
    if rng.chance(50) {
        nodes[nodes.len() - 1 - rng.below(nodes.len().min(3))]
    } else if rng.chance(20) {
        pool.num(rng.value())
    } else {
        nodes[rng.below(nodes.len())]
    }
}

fn operation(rng: &mut Rng, pool: &mut ExprPool, nodes: &[ExprId]) -> ExprId {
    let t = pool.var("t");
    let mut pick = |rng: &mut Rng| pick(rng, pool, nodes);
    const BINARY: [BinaryOp; 5] = [
        BinaryOp::Add,
        BinaryOp::Sub,
        BinaryOp::Mul,
        BinaryOp::Div,
        BinaryOp::Pow,
    ];
    let node = match rng.below(8) {
        0 => Node::Neg(pick(rng)),
        1 | 2 => Node::Binary(BINARY[rng.below(5)], pick(rng), pick(rng)),
        3 => Node::Compare(CmpOp::ALL[rng.below(6)], pick(rng), pick(rng)),
        4 => Node::If(pick(rng), pick(rng), pick(rng)),
        5 => {
            let table = expr::TableId(rng.below(2) as u32);
            if rng.chance(50) {
                Node::Table(table, pick(rng))
            } else {
                Node::TableSlope(table, pick(rng))
            }
        }
        _ => {
            let func = Func::ALL[rng.below(Func::ALL.len())];
            let n = match func.arity() {
                expr::Arity::Exact(n) => n,
                expr::Arity::AtLeast(n) => n + rng.below(3),
            };
            // Input functions read the time as their first argument, as models write them.
            let args: Vec<ExprId> = (0..n)
                .map(|i| {
                    if i == 0
                        && matches!(func, Func::Step | Func::Ramp | Func::Sine)
                        && rng.chance(70)
                    {
                        t
                    } else {
                        pick(rng)
                    }
                })
                .collect();
            Node::Call(func, args)
        }
    };
    pool.try_intern(node).expect("generated nodes are valid")
}

/// One module's worth of expressions with its three evaluators.
struct Batch {
    pool: ExprPool,
    roots: Vec<ExprId>,
    functions: Vec<(FunctionId, std::ops::Range<usize>)>,
    jit: Program,
    interpreter: Program,
}

/// `verify` runs Cranelift's IR verifier too (a quarter of the compile time in the dev profile).
fn batch(rng: &mut Rng, verify: bool) -> Batch {
    let mut pool = new_pool();
    // Distinct roots: hash-consing merges expressions that come out equal.
    let mut seen = std::collections::HashSet::new();
    let mut roots: Vec<ExprId> = Vec::with_capacity(PER_MODULE);
    while roots.len() < PER_MODULE {
        let root = expression(rng, &mut pool);
        if seen.insert(root) {
            roots.push(root);
        }
    }
    let layout = layout();
    let mut builder = ProgramBuilder::new(&pool);
    let mut functions = Vec::new();
    for start in (0..PER_MODULE).step_by(PER_FUNCTION) {
        let range = start..(start + PER_FUNCTION).min(PER_MODULE);
        let outputs: Vec<(ExprId, usize)> = roots[range.clone()]
            .iter()
            .enumerate()
            .map(|(i, &r)| (r, i))
            .collect();
        let id = builder
            .add(&format!("f{start}"), &outputs, &layout)
            .expect("generated expressions read only layout variables");
        functions.push((id, range));
    }
    let interpreter_builder = builder.clone();
    let jit = builder
        .build(&CompileConfig {
            verify,
            ..CompileConfig::with_backend(Backend::Jit)
        })
        .expect("the JIT compiles the generated expressions");
    let interpreter = interpreter_builder
        .build(&CompileConfig::with_backend(Backend::Interpreter))
        .expect("the interpreter accepts the generated expressions");
    Batch {
        pool,
        roots,
        functions,
        jit,
        interpreter,
    }
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Evaluate every expression of `batch` at `POINTS` random inputs with all three evaluators;
/// returns the number of (expression, point) cases checked.
fn check(rng: &mut Rng, batch: &Batch) -> usize {
    let mut evaluator = Evaluator::new(&batch.pool, &batch.roots);
    let (mut jit_scratch, mut interp_scratch) = (batch.jit.scratch(), batch.interpreter.scratch());
    let mut jit_out = vec![0.0; PER_FUNCTION];
    let mut interp_out = vec![0.0; PER_FUNCTION];
    let mut cases = 0;
    for _ in 0..POINTS {
        let v: Vec<f64> = VARIABLES.iter().map(|_| rng.value()).collect();
        let value_of = |name: &str| VARIABLES.iter().position(|&n| n == name).map(|i| v[i]);
        let reference = evaluator
            .eval(&value_of)
            .expect("every variable has a value")
            .to_vec();
        let args = Args {
            t: v[0],
            x: &v[1..3],
            p: &v[3..5],
            z: &v[5..6],
        };
        for &(id, ref range) in &batch.functions {
            let n = range.len();
            batch
                .jit
                .eval(id, args, &mut jit_out[..n], &mut jit_scratch)
                .expect("lengths match");
            batch
                .interpreter
                .eval(id, args, &mut interp_out[..n], &mut interp_scratch)
                .expect("lengths match");
            for (k, root_index) in range.clone().enumerate() {
                let (j, i, e) = (jit_out[k], interp_out[k], reference[root_index]);
                if !(same(j, i) && same(i, e)) {
                    let root = batch.roots[root_index];
                    panic!(
                        "disagreement on `{}` at t, a, b, c, d, w = {v:?}: jit {j:?} ({:#x}), interpreter {i:?} ({:#x}), expr {e:?} ({:#x})",
                        batch.pool.display(root),
                        j.to_bits(),
                        i.to_bits(),
                        e.to_bits()
                    );
                }
                cases += 1;
            }
        }
    }
    cases
}

fn shard(index: usize) {
    let mut rng = Rng(0x4879_6472_6f62_6f6e ^ index as u64);
    let modules = EXPRESSIONS / SHARDS / PER_MODULE;
    let mut cases = 0;
    for _ in 0..modules {
        // The verifier checks the IR of one shard; the others save its cost.
        let batch = batch(&mut rng, index == 0);
        cases += check(&mut rng, &batch);
    }
    assert_eq!(cases, modules * PER_MODULE * POINTS);
}

#[test]
fn differential_shard_0() {
    shard(0);
}

#[test]
fn differential_shard_1() {
    shard(1);
}

#[test]
fn differential_shard_2() {
    shard(2);
}

#[test]
fn differential_shard_3() {
    shard(3);
}
