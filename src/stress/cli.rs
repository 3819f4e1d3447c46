//! `pathlab stress`: runs the cases of [`super::CASES`], prints the table, fails if any check
//! does.

use crate::gpu::GpuContext;
use anyhow::Result;
use clap::Args;

/// Options of `pathlab stress`.
#[derive(Args, Clone)]
pub struct StressArgs {
    /// Smaller images and fewer samples.
    #[arg(long)]
    pub quick: bool,
    /// Run only this case (1–10).
    #[arg(long)]
    pub case: Option<u32>,
    /// Vulkan adapter to use, by part of its name (also PATHLAB_ADAPTER).
    #[arg(long)]
    pub adapter: Option<String>,
}

/// `pathlab stress`: runs the cases of `crate::stress`, prints the table, fails if any check does.
pub fn run_cli(args: &StressArgs) -> Result<()> {
    let ctx = GpuContext::new(args.adapter.as_deref())?;
    let env = super::Env {
        ctx: &ctx,
        quick: args.quick,
    };
    let ids: Vec<u32> = match args.case {
        Some(c) => vec![c],
        None => super::CASES.iter().map(|c| c.id).collect(),
    };
    let mut rows = Vec::new();
    for id in ids {
        let t = std::time::Instant::now();
        let title = super::CASES
            .iter()
            .find(|c| c.id == id)
            .map_or("?", |c| c.title);
        match super::run_case(&env, id) {
            Ok(r) => rows.extend(r),
            Err(e) => rows.push(super::Row {
                case: id,
                check: title.to_string(),
                expected: "runs".into(),
                measured: format!("error: {e:#}"),
                pass: false,
            }),
        }
        eprintln!("case {id} ({title}): {:.1} s", t.elapsed().as_secs_f64());
    }
    println!("{}", super::table(&rows));
    let failed = rows.iter().filter(|r| !r.pass).count();
    println!("{} checks, {failed} failed ({})", rows.len(), ctx.info.name);
    if failed > 0 {
        anyhow::bail!("{failed} stress checks failed");
    }
    Ok(())
}
