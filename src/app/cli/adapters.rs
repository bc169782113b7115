//! `flapsweep adapters`: the GPU adapters wgpu finds.

use crate::backend::gpu::{self, Api};
use clap::Args;

#[derive(Args)]
#[command(after_help = "Each line: backend, adapter name, device type, driver. \
Pick one for `sweep`/`validate` with --backend vulkan|metal|dx12|gl and --adapter TEXT.")]
pub struct AdaptersArgs {}

pub fn run(_: AdaptersArgs) -> Result<(), String> {
    let mut any = false;
    for api in [Api::Vulkan, Api::Metal, Api::Dx12, Api::Gl] {
        for ad in gpu::adapters(api) {
            any = true;
            println!(
                "{:<8} {:<40} {:<14} {} {}",
                api.name(),
                ad.name,
                ad.device_type,
                ad.driver,
                ad.driver_info
            );
        }
    }
    if !any {
        println!("no GPU adapter found; {}", gpu::install_hint(Api::Vulkan));
        println!("sweeps still run with --backend cpu (f32) or --backend reference (f64)");
    }
    Ok(())
}
