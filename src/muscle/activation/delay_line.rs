//! A delay line for signals sampled at the simulation step, with fractional
//! delays by linear interpolation between the two neighbouring samples (so
//! that the output is continuous in the delay, as calibration needs).

/// Delays a signal by `delay` s; before it fills it returns the value it was
/// started with (the signal at rest before t = 0).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DelayLine {
    buf: Vec<f64>,
    pos: usize,
    whole: usize,
    frac: f64,
}

impl DelayLine {
    /// A line delaying by `delay` s at step `dt`, filled with `initial`.
    pub fn new(delay: f64, dt: f64, initial: f64) -> Self {
        let steps = if delay > 0.0 && dt > 0.0 { delay / dt } else { 0.0 };
        // Snap delays within 1e-9 steps of a whole number to it.
        let (whole, frac) = if (steps - steps.round()).abs() < 1e-9 { (steps.round() as usize, 0.0) } else { (steps.floor() as usize, steps - steps.floor()) };
        Self { buf: vec![initial; whole + 2], pos: 0, whole, frac }
    }

    /// Push the newest sample and return the signal `delay` ago.
    #[inline]
    pub fn push(&mut self, x: f64) -> f64 {
        if self.whole == 0 && self.frac == 0.0 {
            return x;
        }
        let n = self.buf.len();
        self.buf[self.pos] = x;
        // buf[pos] is now x(t); x(t − k dt) is at pos − k.
        let at = |k: usize| self.buf[(self.pos + n - k % n) % n];
        let out = if self.frac == 0.0 { at(self.whole) } else { (1.0 - self.frac) * at(self.whole) + self.frac * at(self.whole + 1) };
        self.pos = (self.pos + 1) % n;
        out
    }

    /// The delay in whole steps.
    pub fn len(&self) -> usize {
        self.whole
    }

    /// Whether the line delays at all.
    pub fn is_empty(&self) -> bool {
        self.whole == 0 && self.frac == 0.0
    }
}
