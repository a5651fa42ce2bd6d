//! Undo/redo of design changes: a linear history of whole-state snapshots ([`Edited`]: the
//! design inputs and the requirements; the command pattern reduced to snapshots — they are a
//! few hundred bytes, so storing them is simpler and safer than inverting each edit, as egui's
//! own `Undoer` does for text).
//!
//! The app calls [`History::observe`] once per frame with the inputs as edited and whether an
//! edit is still in progress (a pointer button held — a slider drag, a drag on a plot — or a
//! text field focused). A change is committed as one step only when the edit ends, so a drag
//! across fifty values, or typing `1e-12` digit by digit, is undone in one step.

use crate::core::design::inputs::DesignInputs;
use crate::core::design::requirements::Requirements;

/// What one undo step restores in the app: the design inputs and the requirements they are
/// checked against (both saved in the design file).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edited {
    /// Gains, weights, ranges.
    pub inputs: DesignInputs,
    /// ζ_min, ωn band, settling time, τ_min.
    pub requirements: Requirements,
}

impl Edited {
    /// The app state's inputs and requirements.
    pub fn of(state: &crate::app::state::AppState) -> Self {
        Edited {
            inputs: state.inputs,
            requirements: state.requirements,
        }
    }

    /// Puts these inputs and requirements back into the app state.
    pub fn restore(self, state: &mut crate::app::state::AppState) {
        state.inputs = self.inputs;
        state.requirements = self.requirements;
    }
}

/// Steps kept; the oldest are dropped beyond this.
pub const MAX_STEPS: usize = 200;

/// The history of committed states (the app's: [`Edited`]).
#[derive(Clone, Debug)]
pub struct History<T = Edited> {
    /// States before the current one, oldest first.
    past: Vec<T>,
    /// States undone, the next redo last.
    future: Vec<T>,
    /// The current committed state.
    committed: T,
}

impl<T: Copy + PartialEq> History<T> {
    /// A history whose current state is `inputs`, with nothing to undo.
    pub fn new(inputs: T) -> Self {
        History {
            past: Vec::new(),
            future: Vec::new(),
            committed: inputs,
        }
    }

    /// Records `inputs` as the current state once no edit is in progress (`editing` false);
    /// a new state clears the redo list.
    pub fn observe(&mut self, inputs: &T, editing: bool) {
        if editing || *inputs == self.committed {
            return;
        }
        self.past
            .push(std::mem::replace(&mut self.committed, *inputs));
        if self.past.len() > MAX_STEPS {
            self.past.remove(0);
        }
        self.future.clear();
    }

    /// Whether there is a step to undo, given the inputs as edited (an uncommitted edit can
    /// be undone too).
    pub fn can_undo(&self, inputs: &T) -> bool {
        !self.past.is_empty() || *inputs != self.committed
    }

    /// Whether there is a step to redo.
    pub fn can_redo(&self) -> bool {
        !self.future.is_empty()
    }

    /// Undoes one step: `inputs` becomes the state before it. An uncommitted edit is first
    /// committed, so redo brings it back. Returns whether anything changed.
    pub fn undo(&mut self, inputs: &mut T) -> bool {
        self.observe(inputs, false);
        let Some(prev) = self.past.pop() else {
            return false;
        };
        self.future
            .push(std::mem::replace(&mut self.committed, prev));
        *inputs = self.committed;
        true
    }

    /// Redoes one undone step. Returns whether anything changed.
    pub fn redo(&mut self, inputs: &mut T) -> bool {
        self.observe(inputs, false);
        let Some(next) = self.future.pop() else {
            return false;
        };
        self.past.push(std::mem::replace(&mut self.committed, next));
        *inputs = self.committed;
        true
    }

    /// Steps that can be undone.
    pub fn undo_steps(&self) -> usize {
        self.past.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::core::design::requirements::Requirements;

    fn with_k22(k22: f64) -> DesignInputs {
        let mut d = DesignInputs::default();
        d.classical.k22 = k22;
        d
    }

    #[test]
    fn a_drag_is_one_step_and_redo_is_cleared_by_a_new_edit() {
        let mut h = History::new(with_k22(0.05));
        let mut cur = with_k22(0.05);
        // A drag through 0.06 … 0.10, committed on release.
        for k in [0.06, 0.07, 0.08, 0.09, 0.10] {
            cur = with_k22(k);
            h.observe(&cur, true);
        }
        assert_eq!(h.undo_steps(), 0);
        h.observe(&cur, false);
        assert_eq!(h.undo_steps(), 1);
        // A second edit, then undo twice and redo once.
        cur = with_k22(0.2);
        h.observe(&cur, false);
        assert!(h.undo(&mut cur));
        assert_eq!(cur.classical.k22, 0.10);
        assert!(h.undo(&mut cur));
        assert_eq!(cur.classical.k22, 0.05);
        assert!(!h.undo(&mut cur), "nothing left to undo");
        assert!(h.can_redo());
        assert!(h.redo(&mut cur));
        assert_eq!(cur.classical.k22, 0.10);
        // A new edit clears the redo list.
        cur = with_k22(0.3);
        h.observe(&cur, false);
        assert!(!h.can_redo());
        assert!(!h.redo(&mut cur));
        assert_eq!(cur.classical.k22, 0.3);
    }

    #[test]
    fn an_uncommitted_edit_is_undone_and_redone() {
        let mut h = History::new(with_k22(0.05));
        let mut cur = with_k22(0.07);
        // Still typing (field focused) when undo is pressed.
        h.observe(&cur, true);
        assert!(h.can_undo(&cur));
        assert!(h.undo(&mut cur));
        assert_eq!(cur.classical.k22, 0.05);
        assert!(h.redo(&mut cur));
        assert_eq!(cur.classical.k22, 0.07);
    }

    /// A requirement edit is a step of its own, undone like a gain.
    #[test]
    fn requirement_edits_are_undone_with_the_gains() {
        let start = Edited {
            inputs: with_k22(0.05),
            requirements: Requirements::default(),
        };
        let mut h = History::new(start);
        let mut cur = start;
        cur.requirements.zeta_min = Some(0.3);
        h.observe(&cur, false);
        cur.inputs = with_k22(0.1);
        h.observe(&cur, false);
        assert!(h.undo(&mut cur));
        assert_eq!(cur.inputs.classical.k22, 0.05);
        assert_eq!(cur.requirements.zeta_min, Some(0.3));
        assert!(h.undo(&mut cur));
        assert_eq!(cur, start);
        assert!(h.redo(&mut cur));
        assert_eq!(cur.requirements.zeta_min, Some(0.3));
    }

    #[test]
    fn the_history_is_bounded() {
        let mut h = History::new(with_k22(0.0));
        for i in 1..=(MAX_STEPS + 50) {
            h.observe(&with_k22(i as f64 * 1e-3), false);
        }
        assert_eq!(h.undo_steps(), MAX_STEPS);
        let mut cur = with_k22((MAX_STEPS + 50) as f64 * 1e-3);
        while h.undo(&mut cur) {}
        assert_eq!(
            cur.classical.k22,
            50.0 * 1e-3,
            "the oldest steps were dropped"
        );
    }
}
