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
    let metrics = exolink::metrics::of_study(&doc);
    if let Err(e) = &metrics {
        eprintln!("warning: no dynamics or engineering figures for this design: {e}");
    }
    if as_json {
        let m = metrics.as_ref().map_err(String::as_str);
        println!(
            "{}",
            serde_json::to_string_pretty(&report_json(design, gait, &result, m))?
        );
    } else {
        print!("{}", report_text(design, gait, &result, xi));
    }
    Ok(())
}
