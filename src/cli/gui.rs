//! `exolink gui`: the desktop app.

use super::*;

/// Opens the desktop app.
#[cfg(feature = "gui")]
pub(crate) fn gui(design: Option<PathBuf>) -> Result<()> {
    use exolink::app::{APP_ID, AppOptions, ExolinkApp};
    if let Some(p) = &design {
        // Fail here, in the terminal, rather than in a window that cannot open it.
        load_study(Some(p))?;
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("exolink")
            .with_app_id(APP_ID)
            .with_inner_size([1400.0, 900.0])
            .with_min_inner_size([800.0, 560.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        APP_ID,
        options,
        Box::new(move |cc| {
            Ok(Box::new(ExolinkApp::new(
                cc,
                AppOptions {
                    design_path: design,
                    ..AppOptions::default()
                },
            )))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}

#[cfg(not(feature = "gui"))]
pub(crate) fn gui(design: Option<PathBuf>) -> Result<()> {
    if let Some(p) = &design {
        // A file that cannot be opened is named first, as the app would name it.
        load_study(Some(p))?;
    }
    anyhow::bail!("this exolink was built without the `gui` feature; run a subcommand (see --help)")
}
