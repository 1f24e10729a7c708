//! Newton-step QPs kept between the sessions one [`super::Scheduler`] solves.
//!
//! Building a step's clarabel solver (symbolic factorisation, allocations) costs about as
//! much as one of its solves at T = 48; a session of the layout an earlier one had takes
//! that solver over ([`NewtonStep::reuse`]), which solves as a fresh one would. The pool is
//! shared by clones, so a caller that makes a scheduler per call (the Python package) keeps
//! its QPs by handing every scheduler the same pool.

use std::sync::{Arc, Mutex, PoisonError};

use super::newton_step::NewtonStep;

/// Most steps kept: one per concurrent caller and session layout is plenty.
const CAPACITY: usize = 8;

/// A shared stack of idle Newton steps.
#[derive(Debug, Clone, Default)]
pub struct StepPool {
    steps: Arc<Mutex<Vec<NewtonStep>>>,
}

impl StepPool {
    /// The most recently returned step, if any.
    pub fn take(&self) -> Option<NewtonStep> {
        // A panic elsewhere cannot leave a half-pushed Vec: the stack stays usable.
        self.steps
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .pop()
    }

    /// Number of idle steps.
    pub fn len(&self) -> usize {
        self.steps
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Keeps `step` for a later session (dropped when the pool is full).
    pub fn give(&self, step: NewtonStep) {
        let mut steps = self.steps.lock().unwrap_or_else(PoisonError::into_inner);
        if steps.len() < CAPACITY {
            steps.push(step);
        }
    }
}
