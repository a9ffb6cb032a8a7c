//! The test systems with closed-form solutions, shared by every system test.

use solve::{Direction, EventAction, EventSpec, Rhs, RhsError, Trajectory};

/// A system whose exact solution is known.
pub(crate) trait Exact: Rhs {
    /// The initial state.
    fn x0(&self) -> Vec<f64>;
    /// The exact state at `t`.
    fn exact(&self, t: f64) -> Vec<f64>;
}

/// Largest error of each state over the trajectory, relative to that state's largest exact
/// magnitude (a pointwise relative error means nothing where an oscillation crosses zero).
pub(crate) fn relative_errors<M: Exact>(model: &M, traj: &Trajectory) -> Vec<f64> {
    let n = model.n_states();
    let mut err = vec![0.0f64; n];
    let mut peak = vec![0.0f64; n];
    for (t, row) in traj.times.iter().zip(traj.rows()) {
        let exact = model.exact(*t);
        for i in 0..n {
            err[i] = err[i].max((row[i] - exact[i]).abs());
            peak[i] = peak[i].max(exact[i].abs());
        }
    }
    err.iter().zip(&peak).map(|(e, p)| e / p).collect()
}

/// Underdamped mass–spring–damper `m·ẍ + c·ẋ + k·x = 0`, states `[x, v]`, with an analytic
/// Jacobian.
pub(crate) struct MassSpringDamper {
    pub(crate) m: f64,
    pub(crate) c: f64,
    pub(crate) k: f64,
    pub(crate) x0: f64,
}

impl MassSpringDamper {
    /// 1 kg, 2 Hz, ζ = 0.05, from 10 mm.
    pub(crate) fn book() -> Self {
        let m = 1.0;
        let wn = 2.0 * std::f64::consts::PI * 2.0;
        Self {
            m,
            c: 2.0 * 0.05 * wn * m,
            k: wn * wn * m,
            x0: 0.01,
        }
    }
}

impl Rhs for MassSpringDamper {
    fn n_states(&self) -> usize {
        2
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx[0] = x[1];
        dx[1] = -(self.c * x[1] + self.k * x[0]) / self.m;
        Ok(())
    }
    fn jacobian(&self, _t: f64, _x: &[f64], j: &mut [f64]) -> Option<Result<(), RhsError>> {
        j.copy_from_slice(&[0.0, 1.0, -self.k / self.m, -self.c / self.m]);
        Some(Ok(()))
    }
    fn is_autonomous(&self) -> bool {
        true
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into(), "v".into()]
    }
}

impl Exact for MassSpringDamper {
    fn x0(&self) -> Vec<f64> {
        vec![self.x0, 0.0]
    }
    fn exact(&self, t: f64) -> Vec<f64> {
        let wn = (self.k / self.m).sqrt();
        let zeta = self.c / (2.0 * (self.k * self.m).sqrt());
        let sigma = zeta * wn;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let (s, c) = (wd * t).sin_cos();
        let e = (-sigma * t).exp();
        let x = self.x0 * e * (c + sigma / wd * s);
        let v = -self.x0 * e * (wn * wn / wd) * s;
        vec![x, v]
    }
}

/// Series RLC driven by a voltage step `V`: `L·di/dt = V − R·i − q/C`, `dq/dt = i`, states
/// `[q, i]`, underdamped; no analytic Jacobian (the stiff method differentiates numerically).
pub(crate) struct SeriesRlc {
    pub(crate) r: f64,
    pub(crate) l: f64,
    pub(crate) c: f64,
    pub(crate) v: f64,
}

impl SeriesRlc {
    /// 10 Ω, 0.1 H, 100 µF, 12 V: ω₀ = 316 rad/s, α = 50 /s.
    pub(crate) fn book() -> Self {
        Self {
            r: 10.0,
            l: 0.1,
            c: 1e-4,
            v: 12.0,
        }
    }
}

impl Rhs for SeriesRlc {
    fn n_states(&self) -> usize {
        2
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx[0] = x[1];
        dx[1] = (self.v - self.r * x[1] - x[0] / self.c) / self.l;
        Ok(())
    }
    fn state_names(&self) -> Vec<String> {
        vec!["q".into(), "i".into()]
    }
}

impl Exact for SeriesRlc {
    fn x0(&self) -> Vec<f64> {
        vec![0.0, 0.0]
    }
    fn exact(&self, t: f64) -> Vec<f64> {
        let alpha = self.r / (2.0 * self.l);
        let w0_sq = 1.0 / (self.l * self.c);
        let wd = (w0_sq - alpha * alpha).sqrt();
        let (s, c) = (wd * t).sin_cos();
        let e = (-alpha * t).exp();
        let q = self.c * self.v * (1.0 - e * (c + alpha / wd * s));
        let i = self.c * self.v * e * (w0_sq / wd) * s;
        vec![q, i]
    }
}

/// Parallel RLC driven by a current step `I`: `C·dv/dt = I − v/R − i_L`, `L·di_L/dt = v`,
/// states `[v, i_L]`, overdamped.
pub(crate) struct ParallelRlc {
    pub(crate) r: f64,
    pub(crate) l: f64,
    pub(crate) c: f64,
    pub(crate) i: f64,
}

impl ParallelRlc {
    /// 2 Ω, 10 mH, 100 µF, 2 A: roots about −209 and −4 791 /s.
    pub(crate) fn book() -> Self {
        Self {
            r: 2.0,
            l: 1e-2,
            c: 1e-4,
            i: 2.0,
        }
    }
    fn roots(&self) -> (f64, f64) {
        let alpha = 1.0 / (2.0 * self.r * self.c);
        let w0_sq = 1.0 / (self.l * self.c);
        let d = (alpha * alpha - w0_sq).sqrt();
        (-alpha + d, -alpha - d)
    }
}

impl Rhs for ParallelRlc {
    fn n_states(&self) -> usize {
        2
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx[0] = (self.i - x[0] / self.r - x[1]) / self.c;
        dx[1] = x[0] / self.l;
        Ok(())
    }
    fn state_names(&self) -> Vec<String> {
        vec!["v".into(), "iL".into()]
    }
}

impl Exact for ParallelRlc {
    fn x0(&self) -> Vec<f64> {
        vec![0.0, 0.0]
    }
    fn exact(&self, t: f64) -> Vec<f64> {
        let (s1, s2) = self.roots();
        let (e1, e2) = ((s1 * t).exp(), (s2 * t).exp());
        let il = self.i * (1.0 + (s2 * e1 - s1 * e2) / (s1 - s2));
        let v = self.l * self.i * s1 * s2 * (e1 - e2) / (s1 - s2);
        vec![v, il]
    }
}

/// The stiff case: a pump chamber of compliance `C = 1e-12 m³/Pa` behind a slow, heavily damped
/// load. States `[P, v]`:
/// `dP/dt = (Q_pump − A·v − P/R_leak)/C`, `dv/dt = (A·P − F_load − b·v)/m`.
/// Linear with constant inputs, so the exact solution is `x_eq + V·e^{Λt}·V⁻¹·(x0 − x_eq)`.
pub(crate) struct PumpChamber {
    pub(crate) q_pump: f64,
    pub(crate) area: f64,
    pub(crate) r_leak: f64,
    pub(crate) c: f64,
    pub(crate) f_load: f64,
    pub(crate) b: f64,
    pub(crate) m: f64,
}

impl PumpChamber {
    /// 6 L/min into 1e-12 m³/Pa, 10 cm² piston, 5 kN load, 2e5 N·s/m, 100 kg:
    /// eigenvalues about −6 /s (the load) and −1 995 /s (the chamber).
    pub(crate) fn book() -> Self {
        Self {
            q_pump: 1e-4,
            area: 1e-3,
            r_leak: 1e12,
            c: 1e-12,
            f_load: 5e3,
            b: 2e5,
            m: 100.0,
        }
    }
    fn matrix(&self) -> [[f64; 2]; 2] {
        [
            [-1.0 / (self.r_leak * self.c), -self.area / self.c],
            [self.area / self.m, -self.b / self.m],
        ]
    }
    fn equilibrium(&self) -> [f64; 2] {
        let p = (self.f_load + self.b * self.q_pump / self.area)
            / (self.area + self.b / (self.r_leak * self.area));
        let v = (self.q_pump - p / self.r_leak) / self.area;
        [p, v]
    }
    /// The two (real) eigenvalues.
    pub(crate) fn eigenvalues(&self) -> (f64, f64) {
        let a = self.matrix();
        let tr = a[0][0] + a[1][1];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        let d = (tr * tr / 4.0 - det).sqrt();
        (tr / 2.0 + d, tr / 2.0 - d)
    }
}

impl Rhs for PumpChamber {
    fn n_states(&self) -> usize {
        2
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx[0] = (self.q_pump - self.area * x[1] - x[0] / self.r_leak) / self.c;
        dx[1] = (self.area * x[0] - self.f_load - self.b * x[1]) / self.m;
        Ok(())
    }
    fn jacobian(&self, _t: f64, _x: &[f64], j: &mut [f64]) -> Option<Result<(), RhsError>> {
        let a = self.matrix();
        j.copy_from_slice(&[a[0][0], a[0][1], a[1][0], a[1][1]]);
        Some(Ok(()))
    }
    fn is_autonomous(&self) -> bool {
        true
    }
    fn state_names(&self) -> Vec<String> {
        vec!["P".into(), "v".into()]
    }
}

impl Exact for PumpChamber {
    fn x0(&self) -> Vec<f64> {
        vec![0.0, 0.0]
    }
    fn exact(&self, t: f64) -> Vec<f64> {
        let a = self.matrix();
        let eq = self.equilibrium();
        let (l1, l2) = self.eigenvalues();
        // Eigenvectors (a01, λ − a00); d = x0 − x_eq = c1·w1 + c2·w2.
        let w1 = [a[0][1], l1 - a[0][0]];
        let w2 = [a[0][1], l2 - a[0][0]];
        let d = [-eq[0], -eq[1]];
        let det = w1[0] * w2[1] - w2[0] * w1[1];
        let c1 = (d[0] * w2[1] - w2[0] * d[1]) / det;
        let c2 = (w1[0] * d[1] - d[0] * w1[1]) / det;
        let (e1, e2) = ((l1 * t).exp(), (l2 * t).exp());
        vec![
            eq[0] + c1 * e1 * w1[0] + c2 * e2 * w2[0],
            eq[1] + c1 * e1 * w1[1] + c2 * e2 * w2[1],
        ]
    }
}

/// A relief valve cracking under a constant-flow pump: `C·dP/dt = Q − q_relief(P)` with
/// `q_relief = 0` below `p_crack` and `k·(P − p_crack)` above. One event, `P − p_crack`, rising.
/// The crack time is `C·p_crack/Q`; after it `P = p_crack + (Q/k)(1 − e^{−k(t − t_c)/C})`.
pub(crate) struct ReliefValve {
    pub(crate) c: f64,
    pub(crate) q: f64,
    pub(crate) p_crack: f64,
    pub(crate) k: f64,
    pub(crate) action: EventAction,
}

impl ReliefValve {
    /// 1 L of oil at 1.4 GPa (C = 7.1e-13 m³/Pa), 60 L/min, cracking at 10 MPa, 1 L/s per MPa
    /// of override: cracks at 7.14 ms, then settles with a 0.71 ms time constant.
    pub(crate) fn book() -> Self {
        Self {
            c: 1e-3 / 1.4e9,
            q: 1e-3,
            p_crack: 1e7,
            k: 1e-9,
            action: EventAction::Restart,
        }
    }
    /// The analytic cracking time `C·p_crack/Q`.
    pub(crate) fn crack_time(&self) -> f64 {
        self.c * self.p_crack / self.q
    }
}

impl Rhs for ReliefValve {
    fn n_states(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        let q_relief = if x[0] > self.p_crack {
            self.k * (x[0] - self.p_crack)
        } else {
            0.0
        };
        dx[0] = (self.q - q_relief) / self.c;
        Ok(())
    }
    fn is_autonomous(&self) -> bool {
        true
    }
    fn n_events(&self) -> usize {
        1
    }
    fn event_spec(&self, _index: usize) -> EventSpec {
        EventSpec::new(Direction::Rising, self.action)
    }
    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) -> Result<(), RhsError> {
        g[0] = x[0] - self.p_crack;
        Ok(())
    }
    fn state_names(&self) -> Vec<String> {
        vec!["P".into()]
    }
}

impl Exact for ReliefValve {
    fn x0(&self) -> Vec<f64> {
        vec![0.0]
    }
    fn exact(&self, t: f64) -> Vec<f64> {
        let tc = self.crack_time();
        if t <= tc {
            vec![self.q * t / self.c]
        } else {
            vec![self.p_crack + self.q / self.k * (1.0 - (-self.k * (t - tc) / self.c).exp())]
        }
    }
}
