//! The per-particle state of a rheology model: a few numeric slots and flag bits that a model gives
//! names to ([`StateField`]). Checkpoints, snapshots and measurements read and write a model's
//! state only through the fields it declares ([`super::RheologyModel::STATE`]).

/// Numeric slots per particle. A model needing more raises this (the state is 16 bytes with one).
pub const STATE_REALS: usize = 1;

/// Per-particle material state carried from step to step: `reals` and the bits of `flags`, named
/// by the model's [`StateField`]s. Models without state leave it at its default (zeros).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MaterialState {
    /// Numeric slots (units: the field's).
    pub reals: [f64; STATE_REALS],
    /// Flag bits.
    pub flags: u32,
}

/// Where a state field lives in [`MaterialState`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateSlot {
    /// `reals[k]`.
    Real(usize),
    /// The bits of this mask in `flags` (read as 1 when set, 0 otherwise).
    Flag(u32),
}

/// A named per-particle state field of a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateField {
    /// Name in checkpoints (`theta_rad`).
    pub name: &'static str,
    /// Unit (SI; "1" for a flag).
    pub unit: &'static str,
    /// Its slot.
    pub slot: StateSlot,
    /// Name of the particle field in VTU snapshots (a real as Float64, a flag as Int32); None: not
    /// written to snapshots.
    pub vtu_name: Option<&'static str>,
}

impl StateField {
    /// The field's value at a particle (a flag as 0 or 1).
    #[inline]
    pub fn get(&self, s: &MaterialState) -> f64 {
        match self.slot {
            StateSlot::Real(k) => s.reals[k],
            StateSlot::Flag(m) => f64::from(u8::from(s.flags & m != 0)),
        }
    }

    /// Sets the field (a flag from any non-zero value).
    #[inline]
    pub fn set(&self, s: &mut MaterialState, v: f64) {
        match self.slot {
            StateSlot::Real(k) => s.reals[k] = v,
            StateSlot::Flag(m) => {
                if v != 0.0 {
                    s.flags |= m;
                } else {
                    s.flags &= !m;
                }
            }
        }
    }

    /// Whether the field is a flag.
    pub fn is_flag(&self) -> bool {
        matches!(self.slot, StateSlot::Flag(_))
    }
}

impl MaterialState {
    /// Whether every bit of `mask` is set.
    #[inline]
    pub fn flag(&self, mask: u32) -> bool {
        self.flags & mask == mask
    }

    /// Sets or clears the bits of `mask`.
    #[inline]
    pub fn set_flag(&mut self, mask: u32, on: bool) {
        if on {
            self.flags |= mask;
        } else {
            self.flags &= !mask;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Real fields round-trip their bits; flags read 0/1 and leave the other bits alone.
    #[test]
    fn fields_get_and_set() {
        let theta = StateField {
            name: "a",
            unit: "rad",
            slot: StateSlot::Real(0),
            vtu_name: None,
        };
        let f1 = StateField {
            name: "b",
            unit: "1",
            slot: StateSlot::Flag(1),
            vtu_name: None,
        };
        let f2 = StateField {
            slot: StateSlot::Flag(2),
            ..f1
        };
        let mut s = MaterialState::default();
        theta.set(&mut s, 0.1 + 0.2);
        f2.set(&mut s, 1.0);
        assert_eq!(theta.get(&s).to_bits(), (0.1f64 + 0.2).to_bits());
        assert_eq!((f1.get(&s), f2.get(&s)), (0.0, 1.0));
        f1.set(&mut s, 1.0);
        f2.set(&mut s, 0.0);
        assert_eq!(s.flags, 1);
        assert_eq!(std::mem::size_of::<MaterialState>(), 16);
    }
}
