//! The muscle parameters a model file's `[[mtcs]]` and a muscle file share,
//! defined once: [`muscle_file_struct!`] writes them into both structs
//! (serde's `flatten` does not combine with `deny_unknown_fields`, which
//! keeps a typo from passing silently), with `hill()` and
//! `contraction_params()` to read them.

/// Define a file struct with the shared muscle fields between its own
/// leading and trailing fields (their order is the file's).
macro_rules! muscle_file_struct {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$hmeta:meta])* pub $hf:ident : $ht:ty, )*
        }
        then {
            $( $(#[$tmeta:meta])* pub $tf:ident : $tt:ty, )*
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $( $(#[$hmeta])* pub $hf : $ht, )*
            /// Maximum isometric force F_max (N).
            pub max_isometric_force: f64,
            /// Optimal fibre (CE) length l_opt (m).
            pub optimal_fiber_length: f64,
            /// Tendon (SEE) slack length l_ts (m).
            pub tendon_slack_length: f64,
            /// Pennation angle at optimal fibre length φ₀ (rad).
            #[serde(default)]
            pub pennation_angle_at_optimal: f64,
            /// Maximum contraction velocity (optimal fibre lengths per second).
            pub max_contraction_velocity: f64,
            /// Thelen 2003 curve parameters (used by `thelen2003`, and the source of other models' mappings).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub thelen2003: Option<$crate::model::params::Thelen2003Curves>,
            /// DeGroote–Fregly 2016 parameters (`degroote2016`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub degroote2016: Option<$crate::model::params::DeGroote2016Params>,
            /// Lloyd & Besier 2003 / CEINMS parameters (`lloyd2003`, `lloyd2003_integrated`, `lloyd2003_stiff`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub lloyd2003: Option<$crate::model::params::Lloyd2003Params>,
            /// Günther 2007 / Haeufle 2014 parameters (`haeufle2014`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub haeufle2014: Option<$crate::model::params::Haeufle2014Params>,
            /// van Soest & Bobbert 1993 parameters (`vansoest1993`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub vansoest1993: Option<$crate::model::params::VanSoest1993Params>,
            /// Hof & van den Berg 1981 parameters (`hof1981`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub hof1981: Option<$crate::model::params::Hof1981Params>,
            /// Siebert et al. 2008 parameters (`siebert2008*`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub siebert2008: Option<$crate::model::params::Siebert2008Params>,
            /// MuJoCo's muscle actuator parameters (`mujoco`).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub mujoco: Option<$crate::model::params::MujocoMuscleParams>,
            /// Excitation → activation: OpenSim's first-order constants (a_min is used by every model).
            #[serde(default)]
            pub activation: $crate::model::params::FirstOrderActivation,
            /// Excitation → activation model, when not the first-order one.
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub activation_dynamics: Option<$crate::model::params::ActivationModel>,
            $( $(#[$tmeta])* pub $tf : $tt, )*
        }

        impl $name {
            /// The shared Hill parameters.
            pub fn hill(&self) -> $crate::model::params::HillParameters {
                $crate::model::params::HillParameters {
                    max_isometric_force: self.max_isometric_force,
                    optimal_fiber_length: self.optimal_fiber_length,
                    tendon_slack_length: self.tendon_slack_length,
                    pennation_angle_at_optimal: self.pennation_angle_at_optimal,
                    max_contraction_velocity: self.max_contraction_velocity,
                }
            }

            /// The model-specific parameter blocks.
            pub fn contraction_params(&self) -> $crate::model::params::ContractionParams {
                $crate::model::params::ContractionParams {
                    degroote2016: self.degroote2016,
                    lloyd2003: self.lloyd2003.clone(),
                    haeufle2014: self.haeufle2014,
                    vansoest1993: self.vansoest1993,
                    hof1981: self.hof1981,
                    siebert2008: self.siebert2008,
                    mujoco: self.mujoco,
                }
            }
        }
    };
}

pub(crate) use muscle_file_struct;
