//! A search state: a bit per fact and a value per numeric variable.

/// Facts as a bitset and numeric variables as floats.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// One bit per fact.
    pub bits: Vec<u64>,
    /// One value per numeric variable; NaN when undefined.
    pub vals: Vec<f64>,
}

impl State {
    /// A state with no true fact and the given values.
    pub fn new(n_facts: usize, vals: Vec<f64>) -> State {
        State {
            bits: vec![0; n_facts.div_ceil(64)],
            vals,
        }
    }

    /// Whether a fact holds.
    #[inline]
    pub fn has(&self, f: u32) -> bool {
        self.bits[(f / 64) as usize] >> (f % 64) & 1 == 1
    }

    /// Make a fact true or false.
    #[inline]
    pub fn set(&mut self, f: u32, on: bool) {
        let w = &mut self.bits[(f / 64) as usize];
        if on {
            *w |= 1 << (f % 64);
        } else {
            *w &= !(1 << (f % 64));
        }
    }

    /// The true facts, in increasing order.
    pub fn true_facts(&self) -> impl Iterator<Item = u32> + '_ {
        self.bits.iter().enumerate().flat_map(|(i, &w)| {
            let mut w = w;
            std::iter::from_fn(move || {
                if w == 0 {
                    return None;
                }
                let b = w.trailing_zeros();
                w &= w - 1;
                Some(i as u32 * 64 + b)
            })
        })
    }
}
