//! Parameters of the named physiological effects an MTC can switch on
//! (`[mtcs.effects.<name>]` in the model file, `[effects.<name>]` in a muscle
//! file). Each effect is absent (off) unless its block is present.

use serde::{Deserialize, Serialize};

/// Force depression and enhancement from the mechanical work done since
/// stimulation onset (Kosterina et al. 2012, seed 001: F_mod = K_hist·W, added
/// to the MTC force). brachium keeps the work of shortening W⁺ (done by the
/// muscle) and of stretch W⁻ (done on it) apart, each optionally forgotten
/// with its own time constant τ± (τ = ∞ is Kosterina's form): Ẇ± = P± − W±/τ±; and
/// F_mod = a (K_short W⁺ + K_stretch W⁻), so it vanishes with the activation;
/// W± restart from zero when the activation falls below 1 %.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HistoryParams {
    /// K for the work of shortening (1/m = N/J; negative depresses). Seed 001 SOL: −3.
    pub k_shortening: f64,
    /// K for the work of stretch (1/m; negative enhances, as W⁻ < 0). Seed 001 SOL: −3.
    pub k_stretch: f64,
    /// Memory time constant of the shortening work τ⁺ (s); absent = no forgetting.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau_shortening_s: Option<f64>,
    /// Memory time constant of the stretch work τ⁻ (s); absent = no forgetting.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tau_stretch_s: Option<f64>,
    /// Discard the stretch work of a stretch–shortening cycle: active
    /// shortening cancels the enhancement of the stretch that preceded it
    /// (seed 001 §3 for SOL, after Herzog & Leonard 2000). Stretch after
    /// shortening still counts. Files may spell it by its earlier name
    /// `ignore_stretch_after_shortening`, which named this rule.
    #[serde(default, alias = "ignore_stretch_after_shortening")]
    pub ignore_stretch_before_shortening: bool,
}

impl HistoryParams {
    /// Seed 001 Table 1, mouse soleus: K_hist = −3 m⁻¹ for all work, stretch work of stretch–shortening cycles discarded.
    pub fn kosterina2012_soleus() -> Self {
        Self { k_shortening: -3.0, k_stretch: -3.0, tau_shortening_s: None, tau_stretch_s: None, ignore_stretch_before_shortening: true }
    }
}

/// The EMG's floor, removed from the processed excitation before anything
/// else, the scale kept at MVC. A measurement-side component rather than a
/// physiological one: without it a resting EMG of a few per cent of MVC
/// becomes a few per cent of every muscle's force, which a calibration
/// otherwise absorbs by bending the passive parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EmgFloorParams {
    /// Floor n as a fraction of the MVC amplitude, in [0, [`Self::MAX_LEVEL`]).
    pub level: f64,
    /// How the floor combines with the signal.
    #[serde(default)]
    pub form: EmgFloorForm,
}

/// How an EMG floor combines with the muscle's signal in the amplitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EmgFloorForm {
    /// A baseline the envelope sits on: u' = max(0, u − n)/(1 − n) (the
    /// resting level subtracted from the envelope). Exact for an offset in
    /// the amplitude, and within n²/(2u) of the power form above the floor;
    /// its derivative in n is not zero at n = 0, so a calibration can find it.
    #[default]
    Envelope,
    /// Independent noise, which adds in power: m² = s² + n², so
    /// u' = √(max(0, u² − n²)/(1 − n²)) (noise-variance subtraction; Clancy &
    /// Farry 2000, IEEE Trans Biomed Eng 47:709).
    Power,
}

impl EmgFloorParams {
    /// The floor's upper bound (exclusive), a fraction of the MVC amplitude.
    pub const MAX_LEVEL: f64 = 0.5;

    /// The excitation `u` with the floor removed.
    #[inline]
    pub fn remove(&self, u: f64) -> f64 {
        let n = self.level;
        match self.form {
            EmgFloorForm::Envelope => (u - n).max(0.0) / (1.0 - n),
            EmgFloorForm::Power => ((u * u - n * n).max(0.0) / (1.0 - n * n)).sqrt(),
        }
    }
}

/// Electromechanical delay on the excitation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DelayParams {
    /// Delay (s); elbow flexors 60–84 ms (Vint et al. 2001), calibration range 0–0.1 s.
    pub delay_s: f64,
}

/// Xia & Frey-Law (2008) three-compartment fatigue (MA active, MR resting, MF
/// fatigued) with the elbow rates of Frey-Law et al. (2012), in its
/// fast-recruitment limit (L_D, L_R → ∞: MA follows the demanded activation
/// whenever the unfatigued pool allows): MA = min(a, 1 − MF),
/// ṀF = F·MA − R_r·MF, R_r = r·R while resting (MA < 1 %).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FatigueParams {
    /// Fatigue rate F (1/s); elbow 0.00912.
    pub f: f64,
    /// Recovery rate R (1/s); elbow 0.00094.
    pub r: f64,
    /// Rest recovery multiplier r (3CC-r); 1 is the original 3CC.
    #[serde(default = "one")]
    pub rest_multiplier: f64,
    /// Carry MF from trial to trial in session order, recovering during the
    /// rests between them (`session_time_s` of the trial files); off: every
    /// trial starts fresh.
    #[serde(default, skip_serializing_if = "is_false")]
    pub across_trials: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn one() -> f64 {
    1.0
}

impl Default for FatigueParams {
    /// Frey-Law et al. (2012) elbow: F = 0.00912 1/s, R = 0.00094 1/s, original 3CC.
    fn default() -> Self {
        Self { f: 0.00912, r: 0.00094, rest_multiplier: 1.0, across_trials: false }
    }
}

/// Which length dependence of activation an MTC has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LengthDependenceForm {
    /// Hatze's active-state length dependence (the default).
    #[default]
    Hatze,
    /// Lloyd & Besier (2003) eq 5: the optimal fibre length grows as the
    /// activation falls, l_opt(a) = l_opt (1 + λ (1 − a)).
    LloydBesier,
}

/// Length-dependent activation, in one of two published forms:
///
/// - `hatze` (default): the length dependence of Hatze's γ → q relation with
///   ρ(l̃) = c η (k − 1)/(k − l̃) l̃ (REFERENCE §3), applied as a_eff = a ·
///   q(a, l̃)/q(a, 1) — identity at optimal length, low activations rise with
///   fibre length, full activation nearly unchanged;
/// - `lloyd_besier`: l_opt(a) = l_opt (1 + λ(1 − a)) (Lloyd & Besier 2003,
///   J Biomech 36:765, eq 5; λ = 0.15), applied to the active force as the
///   equivalent activation a_eff = a · f_L(l̃/(1 + λ(1 − a)))/f_L(l̃) with
///   Thelen's active force–length curve (Thelen 2003 eq 4, γ = 0.45).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LengthDependentActivationParams {
    /// Which form.
    #[serde(default)]
    pub form: LengthDependenceForm,
    /// Hatze: ρ₀ = c η at optimal length scale (7.2199 with c 1.37e-4 mol/l, η 5.27e4 l/mol, k 2.9).
    #[serde(default = "c_eta")]
    pub c_eta: f64,
    /// Hatze: k, 2.9.
    #[serde(default = "k_hatze")]
    pub k: f64,
    /// Hatze: ν, 3.
    #[serde(default = "nu")]
    pub nu: f64,
    /// Hatze: q₀, 0.005.
    #[serde(default = "q0")]
    pub q0: f64,
    /// Lloyd & Besier: λ, the relative growth of l_opt at zero activation (0.15 in their paper).
    #[serde(default = "lambda")]
    pub lambda: f64,
}

fn c_eta() -> f64 {
    1.37e-4 * 5.27e4
}
fn k_hatze() -> f64 {
    2.9
}
fn nu() -> f64 {
    3.0
}
fn q0() -> f64 {
    0.005
}
fn lambda() -> f64 {
    0.15
}

impl Default for LengthDependentActivationParams {
    fn default() -> Self {
        Self { form: LengthDependenceForm::Hatze, c_eta: c_eta(), k: k_hatze(), nu: nu(), q0: q0(), lambda: lambda() }
    }
}

impl LengthDependentActivationParams {
    /// Lloyd & Besier's form with relative shift `lambda`.
    pub fn lloyd_besier(lambda: f64) -> Self {
        Self { form: LengthDependenceForm::LloydBesier, lambda, ..Default::default() }
    }
}

/// First-order activation dynamics after the neural (EMG → excitation)
/// filter, Thelen 2003 eqs 1–2 (as OpenSim's Thelen muscle): ȧ = (u − a)/τ,
/// τ = τ_act (0.5 + 1.5 a) while u > a, τ_deact/(0.5 + 1.5 a) otherwise. The
/// Buchanan filter is linear and symmetric; this stage gives the asymmetric
/// rise and fall of real activation (typical τ_act 10–20 ms, τ_deact 40–60 ms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActivationDynamicsParams {
    /// Activation time constant τ_act (s).
    pub tau_act_s: f64,
    /// Deactivation time constant τ_deact (s).
    pub tau_deact_s: f64,
}

/// Post-activation potentiation (seed 000 notes the potentiated post-tetanic
/// twitch its model cannot make). brachium's form, a first-order facilitation
/// state (after the force-facilitation dynamics of J Exp Biol 227:jeb247436,
/// 2024) acting like a Ca²⁺-sensitivity gain: Ṗ = (a P_max − P)/τ_on while the
/// activation exceeds P/P_max, else −P/τ_off; a_eff = a(1 + P)/(1 + P a), which
/// raises twitches and low forces and leaves full activation unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PotentiationParams {
    /// Maximum gain P_max at low activation (elbow flexor PAP after MVC: 0.716, Kohn et al.).
    pub gain: f64,
    /// Build-up time constant τ_on (s).
    pub tau_on_s: f64,
    /// Decay time constant τ_off (s).
    pub tau_off_s: f64,
    /// Carry P from trial to trial in session order, decaying with τ_off
    /// during the rests between them; off: every trial starts unpotentiated.
    #[serde(default, skip_serializing_if = "is_false")]
    pub across_trials: bool,
}

/// The effects switched on for one MTC.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectsConfig {
    /// The EMG noise floor removed from the excitation (a measurement correction).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub emg_floor: Option<EmgFloorParams>,
    /// Work-based force depression / enhancement.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history: Option<HistoryParams>,
    /// Electromechanical delay.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay: Option<DelayParams>,
    /// First-order activation dynamics after the neural filter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub activation_dynamics: Option<ActivationDynamicsParams>,
    /// Fatigue.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fatigue: Option<FatigueParams>,
    /// Length-dependent activation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_dependent_activation: Option<LengthDependentActivationParams>,
    /// Potentiation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub potentiation: Option<PotentiationParams>,
}

impl EffectsConfig {
    /// Names of the effects switched on.
    pub fn enabled(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.emg_floor.is_some() {
            v.push("emg_floor");
        }
        if self.history.is_some() {
            v.push("history");
        }
        if self.delay.is_some() {
            v.push("delay");
        }
        if self.activation_dynamics.is_some() {
            v.push("activation_dynamics");
        }
        if let Some(f) = &self.fatigue {
            v.push(if f.across_trials { "session_fatigue" } else { "fatigue" });
        }
        if self.length_dependent_activation.is_some() {
            v.push("length_dependent_activation");
        }
        if let Some(p) = &self.potentiation {
            v.push(if p.across_trials { "session_potentiation" } else { "potentiation" });
        }
        v
    }
}
