//! Vehicle-and-task pairs on the env skeleton: each folder holds the config (JSON
//! schema and presets), the episode draw, the closed loop, the task's observation,
//! reward terms and envelope, and its `sim::Task` impl (`env.rs`).

pub mod depth;
pub mod pitch;
pub mod positioning;

#[cfg(test)]
mod tests {
    //! The shared sections, across every task: the same bad value gives the same error.

    use crate::error::CoreError;
    use crate::sim::sections::unlisted_keys;
    use crate::sim::TaskConfig;

    fn errors(overrides: &str) -> [Option<CoreError>; 3] {
        [
            super::depth::resolve_config("randomized", overrides).err(),
            super::pitch::resolve_config("randomized", overrides).err(),
            super::positioning::resolve_config("randomized", overrides).err(),
        ]
    }

    #[test]
    fn every_task_rejects_a_bad_shared_value_alike() {
        for (overrides, field) in [
            (r#"{"observation": {"clip": 1e300}}"#, "observation.clip"),
            (r#"{"observation": {"clip": 1000000.5}}"#, "observation.clip"),
            (r#"{"observation": {"clip": 0}}"#, "observation.clip"),
            (r#"{"reward": {"effort_weight": -1}}"#, "reward.effort_weight"),
            (
                r#"{"reward": {"rate_weight": 1e300, "effort_weight": 1e300}}"#,
                "reward",
            ),
            (r#"{"envelope": {"divergence_limit": 0}}"#, "envelope.divergence_limit"),
        ] {
            let [depth, pitch, rov] = errors(overrides);
            assert!(
                matches!(depth, Some(CoreError::Config { field: ref f, .. }) if f == field),
                "{overrides}: {depth:?}"
            );
            assert_eq!(pitch, depth, "{overrides}");
            assert_eq!(rov, depth, "{overrides}");
        }
        // The largest clip is accepted everywhere.
        assert_eq!(errors(r#"{"observation": {"clip": 1e6}}"#), [None, None, None]);
    }

    #[test]
    fn the_section_tables_list_every_key() {
        // `reward.kind` is an option name (checked by serde), not a number with a rule.
        let wrong = unlisted_keys(&super::depth::DepthConfig::default(), &["reward.kind"]);
        assert!(wrong.is_empty(), "AUVDepth: {wrong:?}");
        let wrong = unlisted_keys(&super::pitch::PitchConfig::default(), &[]);
        assert!(wrong.is_empty(), "AUVPitch: {wrong:?}");
        let wrong = unlisted_keys(&super::positioning::RovConfig::default(), &["reward.kind"]);
        assert!(wrong.is_empty(), "ROVPositioning: {wrong:?}");
        // The check can fail: an unlisted key and a listed key the section lacks.
        let wrong = unlisted_keys(
            &super::pitch::PitchConfig::default(),
            &["reward.kind", "reward.pitch_weight"],
        );
        assert_eq!(wrong.len(), 2, "{wrong:?}");
    }

    #[test]
    fn the_observation_clip_is_the_sections() {
        let cfg = super::pitch::resolve_config("nominal", r#"{"observation": {"clip": 3.5}}"#).unwrap();
        assert_eq!(cfg.observation_clip(), 3.5);
    }
}
