//! `--backend auto` keeps the adapters it listed (`$XDG_CACHE_HOME/flapsweep/adapters.json`)
//! under a key of what decides them, and the next run takes them from there instead of loading
//! the drivers again; a change to that key (a loader variable here) lists them afresh.

mod common;
use common::{run_in, stderr, TempDir};

const SPEC: &str = "[kinematics]\nfamily = \"berman-wang\"\nstroke_amplitude_deg = [90, 120]\n\
                    [resolution]\ntime_samples = 8\nblade_elements = 4\n";

#[test]
fn auto_takes_the_adapters_of_an_earlier_run_while_their_key_holds() {
    let d = TempDir::new("adapter-cache");
    std::fs::write(d.join("s.toml"), SPEC).unwrap();
    let cache = d.join("cache");
    let cache_env = cache.display().to_string();
    let sweep = |out: &str, env: &[(&str, &str)]| {
        let mut all = vec![("XDG_CACHE_HOME", cache_env.as_str())];
        all.extend_from_slice(env);
        let o = run_in(d.path(), &["sweep", "s.toml", "--out", out], &all);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
    };

    // The first run lists the adapters and keeps them.
    sweep("a.npy", &[]);
    let file = cache.join("flapsweep").join("adapters.json");
    let kept: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).expect("kept")).unwrap();
    assert!(
        kept["key"].is_string() && kept["adapters"].is_array(),
        "{kept}"
    );

    // A kept list is believed: a software adapter that is not there is named, so auto took the
    // list instead of loading the drivers.
    let mut planted = kept.clone();
    planted["adapters"] = serde_json::json!([{
        "name": "FakePipe", "backend": "vulkan", "device_type": "Cpu",
        "driver": "test", "driver_info": "planted"
    }]);
    std::fs::write(&file, planted.to_string()).unwrap();
    let said = sweep("b.npy", &[]);
    assert!(
        said.contains("the only GPU adapter is the software rasteriser FakePipe (vulkan)"),
        "{said}"
    );
    assert_eq!(
        std::fs::read(d.join("a.npy")).unwrap(),
        std::fs::read(d.join("b.npy")).unwrap(),
        "auto ran on the fast path both times"
    );

    // A kept list naming a hardware adapter that is gone (a driver broken since, its files
    // still there): auto opens what is there, finds it a software one, and still runs on
    // the fast path.
    planted["adapters"] = serde_json::json!([{
        "name": "GoneGPU", "backend": "vulkan", "device_type": "DiscreteGpu",
        "driver": "test", "driver_info": "planted"
    }]);
    std::fs::write(&file, planted.to_string()).unwrap();
    let said = sweep("g.npy", &[]);
    assert!(
        said.contains(
            "backend: cpu (f32, all cores) — auto: the only GPU adapter is the software rasteriser"
        ),
        "{said}"
    );
    assert_eq!(
        std::fs::read(d.join("a.npy")).unwrap(),
        std::fs::read(d.join("g.npy")).unwrap(),
        "auto ran on the fast path"
    );

    // A variable the Vulkan loader reads changes the key: the adapters are listed again.
    let said = sweep("c.npy", &[("VK_LOADER_DEBUG", "none")]);
    assert!(!said.contains("FakePipe"), "{said}");
    let relisted: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_ne!(relisted["key"], kept["key"]);
    assert!(!relisted.to_string().contains("FakePipe"));
}
