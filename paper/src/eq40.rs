//! The paper's printed partially linearized equations
//! (40)-(45) (and the flat-surface (29)-(31), (34)-(39)) against the
//! partial linearization of the generated equations, coefficient by
//! coefficient.
//!
//! Every verdict is computed ([`kanegen_codegen::paper::compare_expr`]):
//! symbolic when the expanded difference is 0, otherwise numerical at
//! Table 1 parameters over sampled ω and curvatures. The only hand-written
//! parts are the first-principles notes on the disagreements
//! ([`analysis`]), printed for whichever pairs the computation finds to
//! disagree.

use std::fmt::Write as _;

use kanegen_codegen::expr::Graph;
use kanegen_codegen::linearize::{TopCase, top_partial_linearization};
use kanegen_codegen::paper::{
    self, ABS_FLOOR, PaperTable, REL_TOL, SAMPLES, Samples, TermComparison, Verdict, compare_table,
};
use kanegen_codegen::top::TopDerivation;

use crate::Error;
use crate::stability::{self, PAPER_FINITE_TIP, PAPER_FIXED_TIP, Stability, rpm};

/// The command that regenerates the committed document.
pub const REGENERATE: &str = "cargo run -q -- eq40 --markdown > docs/eq40-comparison.md";

/// One compared table.
pub struct Compared {
    /// The printed table.
    pub table: PaperTable,
    /// The comparisons, in table order.
    pub terms: Vec<TermComparison>,
}

/// Everything the outputs are made of.
pub struct Report {
    /// The graph holding all expressions.
    pub graph: Graph,
    /// (40)-(45) against the curved-surface linearization.
    pub eq40: Compared,
    /// (34)-(39) against the flat, finite-tip linearization.
    pub eq34: Compared,
    /// (29)-(31) against the flat, fixed-tip linearization.
    pub eq29: Compared,
    /// Critical spin rates from the generated flat linearization.
    pub stability: Stability,
}

fn err(e: impl std::fmt::Display) -> Error {
    Error(e.to_string())
}

/// Derives the top, linearizes it for the three cases, builds the printed
/// tables in the same graph and compares.
pub fn report() -> Result<Report, Error> {
    let mut top = TopDerivation::derive().map_err(err)?;
    let stability = stability::compute(&top)?;
    let curved = top_partial_linearization(&mut top, TopCase::Curved).map_err(err)?;
    let flat = top_partial_linearization(&mut top, TopCase::Flat).map_err(err)?;
    let fixed = top_partial_linearization(&mut top, TopCase::FlatFixedTip).map_err(err)?;
    let g = &mut top.graph;
    let t40 = paper::eq40(g);
    let t34 = paper::eq34(g);
    let t29 = paper::eq29(g);
    let s = Samples::table1(g, SAMPLES);
    let c40 = compare_table(g, &t40, &curved, &s).map_err(err)?;
    let c34 = compare_table(g, &t34, &flat, &s).map_err(err)?;
    let c29 = compare_table(g, &t29, &fixed, &s).map_err(err)?;
    Ok(Report {
        graph: top.graph,
        eq40: Compared {
            table: t40,
            terms: c40,
        },
        eq34: Compared {
            table: t34,
            terms: c34,
        },
        eq29: Compared {
            table: t29,
            terms: c29,
        },
        stability,
    })
}

/// The JSON form: `{"terms": [{"row", "column", "paper", "generated",
/// "agree", "equation", "verdict"}, ...]}` for the 42 pairs of (40)-(42).
pub fn json(r: &Report) -> serde_json::Value {
    let g = &r.graph;
    let terms: Vec<serde_json::Value> = r
        .eq40
        .terms
        .iter()
        .map(|t| {
            serde_json::json!({
                "row": t.row,
                "column": t.column,
                "paper": g.to_text(t.paper),
                "generated": g.to_text(t.generated),
                "agree": t.verdict.agrees(),
                "equation": t.equation,
                "verdict": t.verdict.label(),
            })
        })
        .collect();
    serde_json::json!({ "terms": terms })
}

fn verdict_detail(v: &Verdict) -> String {
    match v {
        Verdict::Symbolic => "agree (symbolic)".into(),
        Verdict::Numeric { max_rel } => {
            format!("agree (numeric, max rel. diff. {max_rel:.1e})")
        }
        Verdict::Disagree { max_rel, failures } => {
            format!("DISAGREE ({failures}/{SAMPLES} samples, max rel. diff. {max_rel:.3})")
        }
    }
}

/// The readable text table.
pub fn text(r: &Report) -> String {
    let g = &r.graph;
    let mut o = String::new();
    for c in [&r.eq40, &r.eq34, &r.eq29] {
        let n = c.terms.len();
        let bad = c.terms.iter().filter(|t| !t.verdict.agrees()).count();
        let _ = writeln!(
            o,
            "Eqs. {}: {} coefficients, {} agree, {} disagree",
            c.table.equations,
            n,
            n - bad,
            bad
        );
        let _ = writeln!(o);
        let _ = writeln!(
            o,
            "  {:<6} {:<7} {:<13} {:<30} expressions",
            "row", "column", "equation", "verdict"
        );
        for t in &c.terms {
            let _ = writeln!(
                o,
                "  {:<6} {:<7} {:<13} {}",
                t.row,
                t.column,
                t.equation,
                verdict_detail(&t.verdict)
            );
            let p = g.to_text(t.paper);
            let q = g.to_text(t.generated);
            if p == q {
                let _ = writeln!(o, "         paper = generated: {p}");
            } else {
                let _ = writeln!(o, "         paper:     {p}");
                let _ = writeln!(o, "         generated: {q}");
            }
            if !t.verdict.agrees() {
                let _ = writeln!(
                    o,
                    "         generated - paper = {}",
                    g.to_text(t.difference)
                );
            }
        }
        let _ = writeln!(o);
    }
    let s = &r.stability;
    let _ = writeln!(
        o,
        "Critical spin (generated, eigenvalues): fixed tip {:.4} rad/s (paper {PAPER_FIXED_TIP}), finite tip {:.4} rad/s (paper {PAPER_FINITE_TIP}); see `kanegen stability`.",
        s.fixed_tip, s.finite_tip
    );
    o
}

/// "eq. 40" for an equation number, the label itself otherwise.
fn eq_ref(label: &str) -> String {
    if label.starts_with(|c: char| c.is_ascii_digit()) {
        format!("eq. {label}")
    } else {
        label.to_string()
    }
}

/// LaTeX of a row name: `u3dot` -> `\dot{u}_{3}`.
fn row_tex(row: &str) -> String {
    let base = row.strip_suffix("dot").unwrap_or(row);
    let (v, i) = base.split_at(1);
    format!("\\dot{{{v}}}_{{{i}}}")
}

/// LaTeX of a column name: `q3` -> `q_{3}`, `hx` -> `h_{x}`.
fn col_tex(col: &str) -> String {
    let (v, i) = col.split_at(1);
    format!("{v}_{{{i}}}")
}

/// First-principles notes on a disagreeing coefficient, written after
/// analysing it (printed only if the computation finds a disagreement).
pub fn analysis(row: &str, column: &str) -> Option<&'static str> {
    match (row, column) {
        ("q2dot", "hx") => Some(
            "The generated coefficient is right; the sign in eq. (42) is a misprint.\n\n\
             1. *The paper's own exact constraint.* Eq. (11) contains \
             $-r_1 u_5 \\cos q_3 \\cos q_4 \\, \\partial h/\\partial q_1$, which at first order is \
             $-\\omega r_1 \\, \\partial h/\\partial q_1$. So (42) contradicts (11). Eq. (41) does \
             match (10): it has $+\\omega r_1 \\, \\partial h/\\partial q_2$.\n\
             2. *Rolling kinematics.* With no slip, $\\mathbf v^R = \\boldsymbol\\omega \\times (R - P) = r_1 \\, \
             \\boldsymbol\\omega \\times \\mathbf n$. For the upright top spinning at $\\omega$ about $\\mathbf c_3$, and \
             $\\mathbf n \\approx -h_x \\mathbf c_1 - h_y \\mathbf c_2 + \\mathbf c_3$, this gives \
             $\\mathbf v^R = r_1 \\omega (h_y \\mathbf c_1 - h_x \\mathbf c_2)$. That is, $\\dot q_1 = +\\omega r_1 h_y$ \
             and $\\dot q_2 = -\\omega r_1 h_x$. Keeping the tilt too, the generated rows are \
             $\\dot q_1 = r_1 u_4 + \\omega r_1 (h_y - q_3)$ and \
             $\\dot q_2 = -r_1 u_3 - \\omega r_1 (h_x + q_4)$. Here $(h_y - q_3, -h_x - q_4)$ is, \
             to first order, $\\mathbf c_3 \\times (\\mathbf n - \\mathbf d_3)$. Because \
             $\\mathbf d_3 \\times \\mathbf n = \\mathbf d_3 \\times (\\mathbf n - \\mathbf d_3)$, the spin-driven drift \
             depends only on the tilt of the axis relative to the local normal.\n\
             3. *Isotropy.* Nothing in the problem singles out a horizontal direction. So rotating \
             the surface about $\\mathbf c_3$ must rotate the drift $(\\dot q_1, \\dot q_2)$ caused by the \
             slope $(h_x, h_y)$ in the same way. The map must therefore be a rotation-scaling \
             $a I + b J$. The generated $(h_y, -h_x)\\,\\omega r_1$ is such a map. The printed \
             $(h_y, +h_x)\\,\\omega r_1$ is a reflection, which no rotation-invariant law can \
             produce. On the bowl, where $\\nabla h$ is radial, the correct drift is purely \
             azimuthal. The printed one has a radial component $2 \\omega r_1 h_x h_y / |\\nabla h|$, \
             nonzero off the axes, and an azimuthal part $\\omega r_1 (h_y^2 - h_x^2)/|\\nabla h|$ \
             that changes sign across the diagonals.",
        ),
        ("u4dot", "hy") => Some(
            "The generated coefficient is right; the (2,2) entry of the slope matrix in eq. (40) \
             has a sign misprint. It matters wherever $h_{xy} \\ne 0$; on the bowl that means off \
             the coordinate axes.\n\n\
             1. *Isotropy.* $(q_3, q_4)$ and $(u_3, u_4)$ are the horizontal components of a small \
             rotation and of the angular velocity, $\\nabla h = (h_x, h_y)$ is a horizontal vector, \
             and $H = \\partial^2 h$ is a symmetric tensor. The slope forcing \
             $(\\dot u_3, \\dot u_4) \\ni C(H) \\nabla h$ must therefore satisfy \
             $C(R H R^T) = R\\, C(H) R^T$ for every rotation $R$ about the vertical. Every such $C$ \
             that is linear in $H$ has the form \
             $a S + b J S + c\\, \\mathrm{tr}(H) I + d\\, \\mathrm{tr}(H) J$. Here $S$ is the traceless part of \
             $H$, $J = \\begin{pmatrix}0&1\\\\-1&0\\end{pmatrix}$, and $a, b, c, d$ are constants. Take the \
             other three curvature entries of the printed slope matrix, all confirmed by the \
             generated equations: $h_{xy}$ at (1,1), $-h_{xx}$ at (1,2) and $h_{yy}$ at (2,1), each \
             times $K_2'$. They alone fix $a = c = 0$, $b = K_2'$, $d = -K_2'/2$, that is \
             $C = -K_2' H J$. Its (2,2) entry is $-h_{xy} K_2'$. The printed $+h_{xy} K_2'$ is not \
             covariant: the printed equations change if the bowl is described in axes rotated by 45°.\n\
             2. *Geometry.* With that sign, the curvature terms of the $\\dot u$ rows collect into \
             $K_2' H (\\theta - J \\nabla h)$, where $\\theta = (q_3, q_4)$ and \
             $\\theta - J\\nabla h = (q_3 - h_y,\\; q_4 + h_x)$. This is the tilt of the top's axis \
             relative to the local surface normal: the same combination that drives the rolling \
             drift in $\\dot q_1, \\dot q_2$. This is expected, because the curvature coupling comes \
             from the rolling contact, and the contact geometry depends only on the axis relative \
             to the normal. In the $\\dot u_3$ row this structure gives $-h_{xx} K_2'$ for $h_y$, \
             as printed. In the $\\dot u_4$ row it gives $-h_{xy} K_2'$ for $h_y$, not the printed \
             $+h_{xy} K_2'$.\n\
             3. *Checks.* The test `generated_eq40_is_isotropic_and_the_printed_one_is_not` \
             (codegen/tests/eq40.rs) checks every 2×2 block of both linearizations under a \
             rotation of the axes. All generated blocks are covariant to 1e-12. The printed ones \
             fail in exactly the two blocks that hold this entry and the $\\dot q_2$ one. The \
             generated equations themselves reproduce the paper's exact flat-surface \
             eqs. (24)-(28) (codegen/tests/flat_surface.rs).",
        ),
        _ => None,
    }
}

fn md_table(o: &mut String, g: &Graph, c: &Compared) {
    let _ = writeln!(o, "| row | column | eq. | paper | generated | verdict |");
    let _ = writeln!(o, "|---|---|---|---|---|---|");
    for t in &c.terms {
        let v = match t.verdict {
            Verdict::Disagree { .. } => format!("**{}**", verdict_detail(&t.verdict)),
            _ => verdict_detail(&t.verdict),
        };
        let _ = writeln!(
            o,
            "| ${}$ | ${}$ | {} | ${}$ | ${}$ | {} |",
            row_tex(t.row),
            col_tex(t.column),
            t.equation,
            g.to_latex(t.paper),
            g.to_latex(t.generated),
            v
        );
    }
}

fn summary_line(c: &Compared) -> String {
    let n = c.terms.len();
    let bad: Vec<String> = c
        .terms
        .iter()
        .filter(|t| !t.verdict.agrees())
        .map(|t| {
            format!(
                "${}$ / ${}$ ({})",
                row_tex(t.row),
                col_tex(t.column),
                eq_ref(t.equation)
            )
        })
        .collect();
    let sym = c
        .terms
        .iter()
        .filter(|t| t.verdict == Verdict::Symbolic)
        .count();
    let mut s = format!(
        "Eqs. {}: {} of {} coefficients agree ({} symbolically)",
        c.table.equations,
        n - bad.len(),
        n,
        sym
    );
    if bad.is_empty() {
        s.push_str("; none disagrees.");
    } else {
        let _ = write!(s, "; {} disagree: {}.", bad.len(), bad.join(", "));
    }
    s
}

/// The Markdown document.
pub fn markdown(r: &Report) -> String {
    let g = &r.graph;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "# Eqs. (40)-(45) against the generated partial linearization\n"
    );
    let _ = writeln!(
        o,
        "<!-- Generated by `kanegen eq40 --markdown`; do not edit. Regenerate with:\n     {REGENERATE}\n     (tests/eq40_cli.rs fails when this file is stale.) -->\n"
    );
    let _ = writeln!(
        o,
        "The generated equations of motion (Kane's method, surface left abstract through \
         $h_x = \\partial h/\\partial q_1$, $h_y$, $h_{{xx}} = \\partial^2 h/\\partial q_1^2$, $h_{{xy}}$, $h_{{yy}}$) \
         are partially linearized as the paper describes. The small quantities are $q_3, q_4, u_3, u_4, h_x, h_y$, \
         expanded about 0. Kept nonlinear are the curvatures $h_{{xx}}, h_{{xy}}, h_{{yy}}$ and the spin $u_5 = \\omega$ \
         (printed as `w`). The applied torque is $\\tau = 0$. The accelerations come from \
         $\\partial(M^{{-1}} f)/\\partial s = M_0^{{-1}}(\\partial f/\\partial s - \\partial M/\\partial s\\, M_0^{{-1}} f_0)$, \
         solved symbolically (`codegen/src/linearize.rs`). The paper's coefficients are coded exactly \
         as printed, with $K_2, G_2, K_2', G_2', B_1, \\hat I_1$ from (35)-(37) and (43)-(45) \
         (`codegen/src/paper.rs`).\n"
    );
    let _ = writeln!(
        o,
        "Every verdict below is computed; none is set by hand. A pair *agrees symbolically* when the \
         difference, multiplied out with like terms collected and denominators kept as canonical atoms, \
         is the constant 0. Otherwise both sides are evaluated at the Table 1 parameters for {SAMPLES} samples \
         ($\\omega = \\pm[1, 400]$ rad/s, $h_{{xx}}, h_{{xy}}, h_{{yy}} \\in [-1, 1]$ 1/cm, fixed seed). \
         The pair agrees when $|p - g| \\le {REL_TOL:e} \\max(|p|, |g|)$ or $|p - g| \\le {ABS_FLOOR:e}$ at every sample.\n"
    );
    let _ = writeln!(o, "## Summary\n");
    for c in [&r.eq40, &r.eq34, &r.eq29] {
        let _ = writeln!(o, "- {}", summary_line(c));
    }
    let s = &r.stability;
    let _ = writeln!(
        o,
        "- Critical spin rates from the generated flat-surface linearization: fixed tip {:.4} rad/s \
         (paper {PAPER_FIXED_TIP}), finite tip {:.4} rad/s (paper {PAPER_FINITE_TIP}).\n",
        s.fixed_tip, s.finite_tip
    );

    let _ = writeln!(o, "## Eqs. (40)-(42), term by term\n");
    let _ = writeln!(
        o,
        "Rows are the state derivatives and columns the small variables. Each entry is the coefficient \
         $\\partial(\\text{{row}})/\\partial(\\text{{column}})$ at the operating point. The zeroth-order terms \
         of the generated linearization are all 0. The $\\dot u_5$ row is the paper's statement after (45) \
         that $\\dot u_5 = 0$.\n"
    );
    md_table(&mut o, g, &r.eq40);
    let _ = writeln!(o);

    let _ = writeln!(o, "## What agrees and what does not\n");
    for row in &r.eq40.table.rows {
        let terms: Vec<&TermComparison> = r.eq40.terms.iter().filter(|t| t.row == *row).collect();
        let list = |pred: &dyn Fn(&Verdict) -> bool| -> Vec<String> {
            terms
                .iter()
                .filter(|t| pred(&t.verdict))
                .map(|t| format!("${}$", col_tex(t.column)))
                .collect()
        };
        let sym = list(&|v| *v == Verdict::Symbolic);
        let num = list(&|v| matches!(v, Verdict::Numeric { .. }));
        let bad = list(&|v| !v.agrees());
        let mut parts = Vec::new();
        if !sym.is_empty() {
            parts.push(format!(
                "{} agree{} symbolically",
                sym.join(", "),
                if sym.len() == 1 { "s" } else { "" }
            ));
        }
        if !num.is_empty() {
            parts.push(format!(
                "{} agree{} numerically",
                num.join(", "),
                if num.len() == 1 { "s" } else { "" }
            ));
        }
        if !bad.is_empty() {
            parts.push(format!(
                "**{} do{} not agree**",
                bad.join(", "),
                if bad.len() == 1 { "es" } else { "" }
            ));
        }
        let _ = writeln!(
            o,
            "- ${}$ ({}): {}.",
            row_tex(row),
            eq_ref(terms[0].equation),
            parts.join("; ")
        );
    }
    let _ = writeln!(o);
    let bad: Vec<&TermComparison> = r
        .eq40
        .terms
        .iter()
        .filter(|t| !t.verdict.agrees())
        .collect();
    if !bad.is_empty() {
        let _ = writeln!(o, "## The disagreements\n");
        for t in bad {
            let _ = writeln!(
                o,
                "### ${}$ / ${}$ ({})\n",
                row_tex(t.row),
                col_tex(t.column),
                eq_ref(t.equation)
            );
            let _ = writeln!(o, "- paper: ${}$", g.to_latex(t.paper));
            let _ = writeln!(o, "- generated: ${}$", g.to_latex(t.generated));
            let _ = writeln!(o, "- generated − paper: ${}$", g.to_latex(t.difference));
            let _ = writeln!(o, "- verdict: {}\n", verdict_detail(&t.verdict));
            match analysis(t.row, t.column) {
                Some(a) => {
                    let _ = writeln!(o, "{a}\n");
                }
                None => {
                    let _ = writeln!(o, "(No analysis has been written for this pair yet.)\n");
                }
            }
        }
    }

    let _ = writeln!(o, "## Flat surface: eqs. (29)-(31) and (34)-(39)\n");
    let _ = writeln!(
        o,
        "The same function, applied to the flat surface ($h \\equiv 0$) with a finite tip and with \
         $r_1 = 0$, recovers eqs. (34)-(39) and (29)-(31):\n"
    );
    for c in [&r.eq34, &r.eq29] {
        let _ = writeln!(o, "### Eqs. {}\n", c.table.equations);
        md_table(&mut o, g, c);
        let _ = writeln!(o);
    }

    let _ = writeln!(o, "## Stability: critical spin rates\n");
    let _ = writeln!(
        o,
        "These come from the generated 4×4 matrix of $(q_3, q_4, u_3, u_4)$ on the flat surface \
         ($h_x = h_y = 0$) at the Table 1 parameters. The critical spin is the smallest $\\omega$ at which \
         no eigenvalue (nalgebra) has a positive real part: the start of the one stable interval of \
         `kanegen eig --system top --surface flat --speed-state u5`, where two pairs of imaginary \
         eigenvalues collide, located as the root of their discriminant (`kanegen stability`).\n"
    );
    let _ = writeln!(
        o,
        "| tip | generated (eigenvalues) | generated $2\\sqrt{{K}}/(G/\\omega)$ | closed form | paper |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|");
    let _ = writeln!(
        o,
        "| fixed, $r_1 = 0$ | {:.4} rad/s ({:.1} RPM) | {:.4} rad/s | (33) $\\sqrt{{4 m g r_2 (I_1 + m r_2^2)}}/I_3$ = {:.4} rad/s | {PAPER_FIXED_TIP} rad/s (1400.6 RPM) |",
        s.fixed_tip,
        rpm(s.fixed_tip),
        s.fixed_tip_generated_closed_form,
        s.fixed_tip_closed_form
    );
    let _ = writeln!(
        o,
        "| finite, $r_1 = 0.064$ | {:.4} rad/s ({:.1} RPM) | {:.4} rad/s | $G_2^2 = 4 K_2$: $\\sqrt{{4 m g r_2 \\hat I_1}}/(I_3 + m r_1 (r_1 + r_2))$ = {:.4} rad/s | {PAPER_FINITE_TIP} rad/s (1282.0 RPM) |",
        s.finite_tip,
        rpm(s.finite_tip),
        s.finite_tip_generated_closed_form,
        s.finite_tip_closed_form
    );
    let ok = (s.fixed_tip - PAPER_FIXED_TIP).abs() <= 0.01
        && (s.finite_tip - PAPER_FINITE_TIP).abs() <= 0.01;
    let _ = writeln!(
        o,
        "\nBoth computed values {} the paper's to 0.01 rad/s.\n",
        if ok {
            "agree with"
        } else {
            "do NOT agree with"
        }
    );

    let _ = writeln!(o, "## Trajectory deviations\n");
    o.push_str(&trajectory_deviations());
    o
}

/// The "Trajectory deviations" table: for each Table 2 case, unpowered and
/// powered, the largest distance between R of the full generated equations
/// and of eq. (40), as printed and with the generated coefficients
/// (DOP853 at rtol = atol = 1e-10, compared on a 0.01 s grid).
fn trajectory_deviations() -> String {
    use kanegen_runtime::simulate::SimConfig;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Largest distance |R_full − R_eq40| between the point R of the full generated equations and of \
         eq. (40), integrated from the same Table 2 state over the paper's run length (DOP853, \
         rtol = atol = 1e-10, compared on a 0.01 s grid; a run that falls is compared up to its fall). \
         \"printed\" is eq. (40)-(45) as printed; \"generated coefficients\" is the same partially \
         linearized form with the coefficients above (`kanegen simulate --model eq40-corrected`).\n"
    );
    let _ = writeln!(
        o,
        "| Case | power | printed: max deviation (cm) | printed: run | generated coefficients: max deviation (cm) | generated coefficients: run |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|");
    let model = kanegen_systems::top::Bowl;
    let base = SimConfig::default();
    let (mut printed_fell, mut corrected_fell, mut runs) = (0, 0, 0);
    let mut case3 = (f64::NAN, f64::NAN);
    for powered in [false, true] {
        for c in &kanegen_runtime::cases::CASES {
            let d = crate::results::eq40_deviation(&model, c, powered, c.duration, &base);
            runs += 1;
            let fell = |r: &Result<(f64, String), String>| {
                r.as_ref().map_or(true, |(_, o)| !o.starts_with("finished"))
            };
            printed_fell += usize::from(fell(&d.printed));
            corrected_fell += usize::from(fell(&d.corrected));
            if c.number == 3 && !powered {
                case3 = (
                    d.printed.as_ref().map_or(f64::NAN, |x| x.0),
                    d.corrected.as_ref().map_or(f64::NAN, |x| x.0),
                );
            }
            let cell = |r: &Result<(f64, String), String>| match r {
                Ok((dev, out)) => (format!("{dev:.4}"), out.clone()),
                Err(e) => ("–".to_string(), format!("error: {e}")),
            };
            let (pd, po) = cell(&d.printed);
            let (cd, co) = cell(&d.corrected);
            let _ = writeln!(
                o,
                "| {} | {} | {pd} | {po} | {cd} | {co} |",
                c.number,
                if powered { "powered" } else { "unpowered" }
            );
        }
    }
    let _ = writeln!(
        o,
        "\nOf these {runs} runs, eq. (40) as printed ends early (falls, or fails) in {printed_fell}, \
         and with the generated coefficients in {corrected_fell} (the full model's own falls are in \
         `kanegen paper`'s extended powered runs). For unpowered Case 3, which the paper \
         integrated both ways and found to agree \"very well\", R of the printed model strays up to \
         {:.4} cm from the full model, and with the generated coefficients {:.4} cm. That the corrected \
         form reproduces the paper's finding and the printed one does not suggests that the paper's own \
         simulations used the right signs and the two errors are in print only.",
        case3.0, case3.1
    );
    o
}
