//! The launch-config key `[federation] ros2_keyless` (keyless `/fom_keyless/*` mirrors
//! for ROS 2 Humble nodes): absent is false, `true` turns it on, a value that is not a
//! boolean is an error naming the key.

use aerofed::exercise::config::LaunchConfig;
use aerofed::input::SourceFile;

fn level_flight_with(extra: &str) -> Result<aerofed::exercise::config::ExerciseSpec, String> {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("launch-configs/p68b-level-49s.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(text.contains("[federation]\n"));
    let text = text.replacen("[federation]\n", &format!("[federation]\n{extra}"), 1);
    LaunchConfig::from_source(&SourceFile::from_text(path, text)).map_err(|e| e.to_string())
}

#[test]
fn ros2_keyless_defaults_to_off_and_can_be_turned_on() {
    let spec = level_flight_with("").unwrap_or_else(|e| panic!("{e}"));
    assert!(!spec.federation.ros2_keyless);
    let spec = level_flight_with("ros2_keyless = true\n").unwrap_or_else(|e| panic!("{e}"));
    assert!(spec.federation.ros2_keyless);
}

#[test]
fn ros2_keyless_must_be_a_boolean() {
    let err = level_flight_with("ros2_keyless = \"yes\"\n")
        .err()
        .unwrap_or_else(|| panic!("a string was accepted"));
    eprintln!("{err}");
    assert!(err.contains("p68b-level-49s.toml"), "{err}");
    assert!(err.contains("ros2_keyless"), "{err}");
}
