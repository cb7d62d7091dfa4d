//! The motion spec parser on arbitrary bytes: an error or a spec, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use ratmotion::Motion;

fuzz_target!(|data: &[u8]| {
    if let Ok(spec) = ratmotion::SpecFile::parse(data, std::path::Path::new("fuzz.json")) {
        for m in &spec.motions {
            let (a, b) = m.motion.domain();
            let p = m.motion.pose(0.5 * (a + b));
            assert!(p.translation.is_finite() && p.rotation.is_finite());
        }
    }
});
