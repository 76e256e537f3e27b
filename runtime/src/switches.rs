//! Switching functions of a generated chain: the values x − c of every comparison x ⋚ c its
//! code branches on (the generator's `eval_switches`). Where one changes sign the chain is only
//! piecewise smooth; the simulator's continuous mode ends a step there, since a Runge–Kutta
//! step across a kink loses its order.

/// The most switching functions any system reports (checked against the generated
/// `MAX_SWITCHES` of each system at compile time).
pub const CAPACITY: usize = 96;

const _: () = {
    assert!(slung_generated::load::MAX_SWITCHES <= CAPACITY);
    assert!(slung_generated::load_quadrotor::MAX_SWITCHES <= CAPACITY);
    assert!(slung_generated::quad3d::MAX_SWITCHES <= CAPACITY);
    assert!(slung_generated::quad2d::MAX_SWITCHES <= CAPACITY);
};

/// A fixed-capacity list of switching-function values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switches {
    values: [f64; CAPACITY],
    len: usize,
}

impl Default for Switches {
    fn default() -> Self {
        Switches {
            values: [0.0; CAPACITY],
            len: 0,
        }
    }
}

impl Switches {
    /// The first `len` values of a generated system's `eval_switches` output.
    pub fn from_generated<const N: usize>(values: &[f64; N], len: usize) -> Switches {
        let mut s = Switches::default();
        let n = len.min(N).min(CAPACITY);
        s.values[..n].copy_from_slice(&values[..n]);
        s.len = n;
        s
    }

    pub fn values(&self) -> &[f64] {
        &self.values[..self.len]
    }

    /// Whether any value changed sign from `before` (zero counts as positive).
    pub fn crossed_from(&self, before: &Switches) -> bool {
        self.values()
            .iter()
            .zip(before.values())
            .any(|(a, b)| (*a < 0.0) != (*b < 0.0))
    }
}
