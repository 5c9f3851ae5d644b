//! Fixed-step integrators, kept apart from the dynamics they integrate.
//!
//! A state type implements [`OdeState`]; the integrator takes the derivative as a
//! closure, so the same RK4 serves the rigid body alone and a vehicle with engine and
//! actuator states. The closure is told which stage it evaluates, so a caller that checks
//! its values can say where a non-finite one first appeared.

/// A state that can be advanced by a derivative.
pub trait OdeState: Sized {
    /// Its time derivative.
    type Derivative: Clone;
    /// `self + k · d`.
    fn add_scaled(&self, d: &Self::Derivative, k: f64) -> Self;
    /// `acc + w · d`: the weighted sum of a step's stage derivatives (RK4:
    /// `k1 + 2 k2 + 2 k3 + k4`, summed in that order from `k1`).
    fn accumulate(acc: &mut Self::Derivative, d: &Self::Derivative, w: f64);
    /// Brings the state back onto its manifold after a step (e.g. a unit quaternion).
    fn renormalize(&mut self) {}
}

/// The fixed-step integration scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Classical fourth-order Runge-Kutta (four derivative evaluations a step).
    #[default]
    Rk4,
    /// Forward Euler (one evaluation a step): for comparison only.
    Euler,
}

impl Integrator {
    /// The name printed in reports.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Rk4 => "rk4",
            Integrator::Euler => "euler",
        }
    }

    /// Parses a name as printed by [`Integrator::name`].
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "rk4" => Some(Integrator::Rk4),
            "euler" => Some(Integrator::Euler),
            _ => None,
        }
    }

    /// Advances `x` at time `t_s` by `h_s`. `f(stage, t, x)` returns the derivative;
    /// `stage` is 0..4 (RK4), so a caller can tell the stages apart (the simulation's
    /// diagnosis of a non-finite state names the first that produced one). Returns the
    /// new state and the stage-0 derivative (the derivative at `x`).
    ///
    /// The stages after the first are one loop. The derivative cannot fail: each is
    /// written where the integrator keeps it (a fallible closure, returning a `Result`
    /// moved out by `?`, cost a quarter of the NESC brick's step once its derivative
    /// outgrew what the compiler moves inline: a vehicle's derivative is over 200 bytes,
    /// and the moves became `memcpy` calls).
    #[inline]
    pub fn step<S, F>(self, x: &S, t_s: f64, h_s: f64, mut f: F) -> (S, S::Derivative)
    where
        S: OdeState,
        F: FnMut(usize, f64, &S) -> S::Derivative,
    {
        // Stage i is evaluated at t + c[i]·h from x + c[i]·h·k(i-1) and weighs w[i];
        // the step is x + h/div·Σ w[i]·k(i).
        let (stages, c, w, div): (usize, [f64; 4], [f64; 4], f64) = match self {
            Integrator::Rk4 => (4, [0.0, 0.5, 0.5, 1.0], [1.0, 2.0, 2.0, 1.0], 6.0),
            Integrator::Euler => (1, [0.0; 4], [1.0; 4], 1.0),
        };
        // w[0] = 1: the sum starts as k1 itself.
        let k1 = f(0, t_s, x);
        let mut sum = k1.clone();
        let mut last: Option<S::Derivative> = None;
        for i in 1..stages {
            let x_i = x.add_scaled(last.as_ref().unwrap_or(&k1), c[i] * h_s);
            let k = f(i, t_s + c[i] * h_s, &x_i);
            S::accumulate(&mut sum, &k, w[i]);
            last = Some(k);
        }
        let mut y = x.add_scaled(&sum, h_s / div);
        y.renormalize();
        (y, k1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Copy)]
    struct Osc([f64; 2]);
    impl OdeState for Osc {
        type Derivative = [f64; 2];
        fn add_scaled(&self, d: &[f64; 2], k: f64) -> Self {
            Osc([self.0[0] + k * d[0], self.0[1] + k * d[1]])
        }
        fn accumulate(acc: &mut [f64; 2], d: &[f64; 2], w: f64) {
            acc[0] += w * d[0];
            acc[1] += w * d[1];
        }
    }

    fn run(integ: Integrator, h: f64) -> f64 {
        let mut x = Osc([1.0, 0.0]);
        let n = (std::f64::consts::TAU / h).round() as usize;
        for i in 0..n {
            x = integ
                .step(&x, i as f64 * h, h, |_, _, s: &Osc| [s.0[1], -s.0[0]])
                .0;
        }
        (x.0[0] - 1.0).abs() + x.0[1].abs()
    }

    #[test]
    fn rk4_is_fourth_order() {
        let h = std::f64::consts::TAU / 200.0;
        let e1 = run(Integrator::Rk4, h);
        let e2 = run(Integrator::Rk4, h / 2.0);
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.2, "order {order}");
        assert!(run(Integrator::Euler, h) > 1e3 * e1);
    }

    #[test]
    fn stages_come_in_order_with_their_times() {
        let x = Osc([1.0, 0.0]);
        let mut seen = Vec::new();
        let (_, k1) = Integrator::Rk4.step(&x, 2.0, 0.1, |stage, t, s: &Osc| {
            seen.push((stage, t));
            [s.0[1], -s.0[0]]
        });
        assert_eq!(seen, [(0, 2.0), (1, 2.05), (2, 2.05), (3, 2.1)]);
        assert_eq!(k1, [0.0, -1.0]);
        seen.clear();
        Integrator::Euler.step(&x, 2.0, 0.1, |stage, t, _: &Osc| {
            seen.push((stage, t));
            [0.0, 0.0]
        });
        assert_eq!(seen, [(0, 2.0)]);
    }
}
