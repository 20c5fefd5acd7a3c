//! `obdkit modules`: the all-modules scan as text or JSON, and `--clear ADDRESS --yes` for
//! one module's ClearDiagnosticInformation (refused without `--yes`, as `dtc --clear`).

use std::io::Write;

use super::Out;
use crate::cli::ModulesArgs;
use crate::exit::Exit;
use crate::vehicle::{ClearConfirmation, Vehicle};

/// Run `obdkit modules` with `args`.
pub(super) fn run(o: &mut Out<'_>, v: &mut dyn Vehicle, args: &ModulesArgs) -> Exit {
    if args.clear.is_some() {
        return clear_module(o, v, args);
    }
    match v.modules() {
        Err(e) => o.vehicle_error(&e),
        Ok(r) if o.json => o.json(&r),
        Ok(r) => {
            let _ = write!(o.out, "{}", crate::modules_text::text(&r));
            Exit::Ok
        }
    }
}

/// Why `modules --clear` refuses without `--yes` (printed, exit 3).
pub(super) const MODULE_CLEAR_REFUSAL: &str = "refusing to clear a module's codes without --yes.
Clearing (ClearDiagnosticInformation) erases the module's stored codes and their freeze
frames. Then run: obdkit modules --clear ADDRESS --yes";

fn clear_module(o: &mut Out<'_>, v: &mut dyn Vehicle, args: &crate::cli::ModulesArgs) -> Exit {
    let Some(addr) = args.clear.as_deref() else {
        return Exit::Ok;
    };
    let Some(target) = crate::modules_text::parse_address(addr) else {
        return o.fail(
            Exit::Usage,
            "usage",
            &format!("{addr:?} is not a module address (7E0-7E7, 18DAxxF1 or a K-line address xx)"),
        );
    };
    let Some(confirmation) = ClearConfirmation::from_cli_flag(args.yes) else {
        return o.fail(Exit::Refused, "refused", MODULE_CLEAR_REFUSAL);
    };
    match v.clear_module(target, confirmation) {
        Err(e) => o.vehicle_error(&e),
        Ok(()) if o.json => o.json(&serde_json::json!({ "cleared": target.request_label() })),
        Ok(()) => {
            let _ = writeln!(
                o.out,
                "codes of the module at {} cleared",
                target.request_label()
            );
            Exit::Ok
        }
    }
}
