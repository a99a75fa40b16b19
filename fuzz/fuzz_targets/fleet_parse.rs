//! Fleet loader: arbitrary bytes → `comanip_fleet::parse`. Property: no panic; a
//! fleet that parses has a valid configuration, and its first controller step is
//! finite and within bounds or an error with zeroed commands.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(fleet) = comanip_fleet::parse(text) {
        let cfg = fleet.config;
        assert_eq!(cfg.validate(), Ok(()), "parse accepted an invalid config");
        assert!(
            fleet.step() > 0.0 && fleet.step().is_finite(),
            "step {}",
            fleet.step()
        );
        assert!(
            fleet.duration() >= 0.0 && fleet.duration().is_finite(),
            "duration {}",
            fleet.duration()
        );
        let states: Vec<_> = cfg
            .robots()
            .iter()
            .map(comanip_core::RobotState::initial)
            .collect();
        let reference = comanip_core::Reference::zero();
        comanip_fuzz::check_step::<f64>(&cfg, &states, 0.0, Some(&reference));
        comanip_fuzz::check_step::<f32>(&cfg, &states, 0.0, Some(&reference));
    }
});
