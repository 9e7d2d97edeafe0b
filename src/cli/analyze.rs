//! `exolink analyze`: evaluation of a study.

use super::*;

pub(crate) fn analyze(
    design: Option<&Path>,
    gait: Option<&Path>,
    samples: usize,
    xi: Option<f64>,
    as_json: bool,
) -> Result<()> {
    let doc = load_study_with_gait(design, gait)?;
    let xi = xi.unwrap_or(doc.settings.xi_mm);
    let (design, gait) = (&doc.design, &doc.gait.gait);
    let ev = Evaluator::new(gait, &design.linkage)?;
    let result = evaluate(&ev, &design.prepare(), samples);
    if as_json {
        let metrics = exolink::metrics::of_study(&doc).ok();
        println!(
            "{}",
            serde_json::to_string_pretty(&report_json(design, gait, &result, metrics.as_ref()))?
        );
    } else {
        print!("{}", report_text(design, gait, &result, xi));
    }
    Ok(())
}
