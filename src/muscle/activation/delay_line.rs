//! A fixed-length delay line for signals sampled at the simulation step.

/// Delays a signal by a whole number of steps; before it fills it returns the
/// value it was started with (the signal at rest before t = 0).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DelayLine {
    buf: Vec<f64>,
    pos: usize,
}

impl DelayLine {
    /// A line delaying by `delay` s at step `dt`, filled with `initial`.
    pub fn new(delay: f64, dt: f64, initial: f64) -> Self {
        let n = if delay > 0.0 && dt > 0.0 { (delay / dt).round() as usize } else { 0 };
        Self { buf: vec![initial; n], pos: 0 }
    }

    /// Push the newest sample and return the sample from `delay` ago.
    #[inline]
    pub fn push(&mut self, x: f64) -> f64 {
        if self.buf.is_empty() {
            return x;
        }
        let out = std::mem::replace(&mut self.buf[self.pos], x);
        self.pos = (self.pos + 1) % self.buf.len();
        out
    }

    /// The delay in steps.
    pub fn len(&self) -> usize {
        self.buf.len()
    }

    /// Whether the line delays at all.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }
}
