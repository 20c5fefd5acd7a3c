//! The service 01 / 02 PID table (ISO 15031-5 Annex B; formulas as publicly documented
//! for SAE J1979 PIDs), sorted by PID for binary search, written as one compact row per PID
//! ([`pid_table!`]):
//!
//! ```text
//! (PID "name" "short" data-bytes => Kind)
//! (PID "name" "short" data-bytes => Unit @ first-byte x width u|i * (scale) + (offset))
//! (PID "name" "short" data-bytes => [ "field name" "field short" Unit @ ... , ... ])
//! ```
//!
//! The second form is one linear field with the PID's own name; `u` / `i` is an unsigned /
//! two's complement raw value; the value is `raw * scale + offset` in `Unit`.

use super::{Field, PidInfo, PidKind};
use crate::unit::Unit;

/// One [`Field`] of a row of [`pid_table!`].
macro_rules! pid_field {
    ($name:literal $short:literal $unit:ident @ $at:literal x $w:literal $sg:ident
        * ($scale:expr) + ($off:expr)) => {
        Field {
            name: $name,
            short: $short,
            unit: Unit::$unit,
            at: $at,
            width: $w,
            signed: pid_field!(@signed $sg),
            scale: $scale,
            offset: $off,
        }
    };
    (@signed u) => {
        false
    };
    (@signed i) => {
        true
    };
}

/// One row of [`pid_table!`] as a [`PidInfo`].
macro_rules! pid_row {
    ($pid:literal $name:literal $short:literal $len:literal => [$(
        $fname:literal $fshort:literal $unit:ident @ $at:literal x $w:literal $sg:ident
            * ($scale:expr) + ($off:expr)
    ),* $(,)?]) => {
        PidInfo {
            pid: $pid,
            name: $name,
            short: $short,
            len: $len,
            kind: PidKind::Linear(&[$(
                pid_field!($fname $fshort $unit @ $at x $w $sg * ($scale) + ($off))
            ),*]),
        }
    };
    ($pid:literal $name:literal $short:literal $len:literal => $unit:ident @ $at:literal
        x $w:literal $sg:ident * ($scale:expr) + ($off:expr)) => {
        PidInfo {
            pid: $pid,
            name: $name,
            short: $short,
            len: $len,
            kind: PidKind::Linear(&[
                pid_field!($name $short $unit @ $at x $w $sg * ($scale) + ($off))
            ]),
        }
    };
    ($pid:literal $name:literal $short:literal $len:literal => $kind:ident) => {
        PidInfo {
            pid: $pid,
            name: $name,
            short: $short,
            len: $len,
            kind: PidKind::$kind,
        }
    };
}

/// The table: one parenthesised row per PID (module docs).
macro_rules! pid_table {
    ($( ( $($row:tt)* ) ),* $(,)?) => {
        &[$( pid_row!($($row)*) ),*]
    };
}

/// Every PID this crate decodes, sorted by PID.
#[rustfmt::skip]
pub static PIDS: &[PidInfo] = pid_table! {
    (0x00 "PIDs supported [01-20]" "pids_00" 4 => Supported),
    (0x01 "Monitor status since DTCs cleared" "status" 4 => MonitorStatus),
    (0x02 "DTC that caused the freeze frame" "freeze_dtc" 2 => FreezeDtc),
    (0x03 "Fuel system status" "fuel_status" 2 => FuelSystem),
    (0x04 "Calculated engine load" "load" 1 => Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x05 "Engine coolant temperature" "coolant" 1 => Celsius @ 0 x 1 u * (1.0) + (-40.0)),
    (0x06 "Short term fuel trim bank 1" "stft1" 1 =>
        Percent @ 0 x 1 u * (100.0 / 128.0) + (-100.0)),
    (0x07 "Long term fuel trim bank 1" "ltft1" 1 => Percent @ 0 x 1 u * (100.0 / 128.0) + (-100.0)),
    (0x08 "Short term fuel trim bank 2" "stft2" 1 =>
        Percent @ 0 x 1 u * (100.0 / 128.0) + (-100.0)),
    (0x09 "Long term fuel trim bank 2" "ltft2" 1 => Percent @ 0 x 1 u * (100.0 / 128.0) + (-100.0)),
    (0x0A "Fuel pressure (gauge)" "fuel_pressure" 1 => KiloPascal @ 0 x 1 u * (3.0) + (0.0)),
    (0x0B "Intake manifold absolute pressure" "map" 1 => KiloPascal @ 0 x 1 u * (1.0) + (0.0)),
    (0x0C "Engine speed" "rpm" 2 => Rpm @ 0 x 2 u * (0.25) + (0.0)),
    (0x0D "Vehicle speed" "speed" 1 => KmPerHour @ 0 x 1 u * (1.0) + (0.0)),
    (0x0E "Ignition timing advance (cylinder 1)" "timing" 1 => [
        "Ignition timing advance" "timing" Degree @ 0 x 1 u * (0.5) + (-64.0),
    ]),
    (0x0F "Intake air temperature" "iat" 1 => Celsius @ 0 x 1 u * (1.0) + (-40.0)),
    (0x10 "Mass air flow rate" "maf" 2 => GramsPerSecond @ 0 x 2 u * (0.01) + (0.0)),
    (0x11 "Absolute throttle position" "throttle" 1 => Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x12 "Commanded secondary air status" "secondary_air" 1 => SecondaryAir),
    (0x13 "Oxygen sensors present (2 banks)" "o2_present" 1 => O2Present2),
    (0x14 "O2 sensor 1 (bank 1 sensor 1, PID 13 layout) voltage and trim" "o2s1" 2 => [
        "O2 sensor 1 voltage" "o2s1_v" Volt @ 0 x 1 u * (1.0 / 200.0) + (0.0),
        "O2 sensor 1 short term fuel trim" "o2s1_trim"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x15 "O2 sensor 2 (bank 1 sensor 2, PID 13 layout) voltage and trim" "o2s2" 2 => [
        "O2 sensor 2 voltage" "o2s2_v" Volt @ 0 x 1 u * (1.0 / 200.0) + (0.0),
        "O2 sensor 2 short term fuel trim" "o2s2_trim"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x16 "O2 sensor 3 (bank 1 sensor 3, PID 13 layout) voltage and trim" "o2s3" 2 => [
        "O2 sensor 3 voltage" "o2s3_v" Volt @ 0 x 1 u * (1.0 / 200.0) + (0.0),
        "O2 sensor 3 short term fuel trim" "o2s3_trim"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x17 "O2 sensor 4 (bank 1 sensor 4, PID 13 layout) voltage and trim" "o2s4" 2 => [
        "O2 sensor 4 voltage" "o2s4_v" Volt @ 0 x 1 u * (1.0 / 200.0) + (0.0),
        "O2 sensor 4 short term fuel trim" "o2s4_trim"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x18 "O2 sensor 5 (bank 2 sensor 1, PID 13 layout) voltage and trim" "o2s5" 2 => [
        "O2 sensor 5 voltage" "o2s5_v" Volt @ 0 x 1 u * (1.0 / 200.0) + (0.0),
        "O2 sensor 5 short term fuel trim" "o2s5_trim"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x19 "O2 sensor 6 (bank 2 sensor 2, PID 13 layout) voltage and trim" "o2s6" 2 => [
        "O2 sensor 6 voltage" "o2s6_v" Volt @ 0 x 1 u * (1.0 / 200.0) + (0.0),
        "O2 sensor 6 short term fuel trim" "o2s6_trim"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x1A "O2 sensor 7 (bank 2 sensor 3, PID 13 layout) voltage and trim" "o2s7" 2 => [
        "O2 sensor 7 voltage" "o2s7_v" Volt @ 0 x 1 u * (1.0 / 200.0) + (0.0),
        "O2 sensor 7 short term fuel trim" "o2s7_trim"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x1B "O2 sensor 8 (bank 2 sensor 4, PID 13 layout) voltage and trim" "o2s8" 2 => [
        "O2 sensor 8 voltage" "o2s8_v" Volt @ 0 x 1 u * (1.0 / 200.0) + (0.0),
        "O2 sensor 8 short term fuel trim" "o2s8_trim"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x1C "OBD standard this vehicle conforms to" "obd_standard" 1 => ObdStandard),
    (0x1D "Oxygen sensors present (4 banks)" "o2_present4" 1 => O2Present4),
    (0x1E "Auxiliary input status" "aux_input" 1 => AuxInput),
    (0x1F "Run time since engine start" "runtime" 2 => Second @ 0 x 2 u * (1.0) + (0.0)),
    (0x20 "PIDs supported [21-40]" "pids_20" 4 => Supported),
    (0x21 "Distance travelled with MIL on" "mil_distance" 2 => Kilometre @ 0 x 2 u * (1.0) + (0.0)),
    (0x22 "Fuel rail pressure (relative to manifold vacuum)" "rail_rel" 2 => [
        "Fuel rail pressure (relative)" "rail_rel" KiloPascal @ 0 x 2 u * (0.079) + (0.0),
    ]),
    (0x23 "Fuel rail gauge pressure" "rail_pressure" 2 => KiloPascal @ 0 x 2 u * (10.0) + (0.0)),
    (0x24 "O2 sensor 1 wide range: equivalence ratio and voltage" "o2s1_wr" 4 => [
        "O2 sensor 1 equivalence ratio" "o2s1_wr_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 1 voltage" "o2s1_wr_v" Volt @ 2 x 2 u * (8.0 / 65536.0) + (0.0),
    ]),
    (0x25 "O2 sensor 2 wide range: equivalence ratio and voltage" "o2s2_wr" 4 => [
        "O2 sensor 2 equivalence ratio" "o2s2_wr_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 2 voltage" "o2s2_wr_v" Volt @ 2 x 2 u * (8.0 / 65536.0) + (0.0),
    ]),
    (0x26 "O2 sensor 3 wide range: equivalence ratio and voltage" "o2s3_wr" 4 => [
        "O2 sensor 3 equivalence ratio" "o2s3_wr_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 3 voltage" "o2s3_wr_v" Volt @ 2 x 2 u * (8.0 / 65536.0) + (0.0),
    ]),
    (0x27 "O2 sensor 4 wide range: equivalence ratio and voltage" "o2s4_wr" 4 => [
        "O2 sensor 4 equivalence ratio" "o2s4_wr_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 4 voltage" "o2s4_wr_v" Volt @ 2 x 2 u * (8.0 / 65536.0) + (0.0),
    ]),
    (0x28 "O2 sensor 5 wide range: equivalence ratio and voltage" "o2s5_wr" 4 => [
        "O2 sensor 5 equivalence ratio" "o2s5_wr_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 5 voltage" "o2s5_wr_v" Volt @ 2 x 2 u * (8.0 / 65536.0) + (0.0),
    ]),
    (0x29 "O2 sensor 6 wide range: equivalence ratio and voltage" "o2s6_wr" 4 => [
        "O2 sensor 6 equivalence ratio" "o2s6_wr_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 6 voltage" "o2s6_wr_v" Volt @ 2 x 2 u * (8.0 / 65536.0) + (0.0),
    ]),
    (0x2A "O2 sensor 7 wide range: equivalence ratio and voltage" "o2s7_wr" 4 => [
        "O2 sensor 7 equivalence ratio" "o2s7_wr_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 7 voltage" "o2s7_wr_v" Volt @ 2 x 2 u * (8.0 / 65536.0) + (0.0),
    ]),
    (0x2B "O2 sensor 8 wide range: equivalence ratio and voltage" "o2s8_wr" 4 => [
        "O2 sensor 8 equivalence ratio" "o2s8_wr_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 8 voltage" "o2s8_wr_v" Volt @ 2 x 2 u * (8.0 / 65536.0) + (0.0),
    ]),
    (0x2C "Commanded EGR" "egr" 1 => Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x2D "EGR error" "egr_error" 1 => Percent @ 0 x 1 u * (100.0 / 128.0) + (-100.0)),
    (0x2E "Commanded evaporative purge" "purge" 1 => Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x2F "Fuel tank level input" "fuel_level" 1 => Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x30 "Warm-ups since DTCs cleared" "warmups" 1 => Count @ 0 x 1 u * (1.0) + (0.0)),
    (0x31 "Distance travelled since DTCs cleared" "clr_distance" 2 => [
        "Distance since DTCs cleared" "clr_distance" Kilometre @ 0 x 2 u * (1.0) + (0.0),
    ]),
    (0x32 "Evap system vapour pressure" "evap_pressure" 2 => Pascal @ 0 x 2 i * (0.25) + (0.0)),
    (0x33 "Barometric pressure" "baro" 1 => KiloPascal @ 0 x 1 u * (1.0) + (0.0)),
    (0x34 "O2 sensor 1 wide range: equivalence ratio and current" "o2s1_wrc" 4 => [
        "O2 sensor 1 equivalence ratio" "o2s1_wrc_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 1 current" "o2s1_wrc_ma" MilliAmpere @ 2 x 2 u * (1.0 / 256.0) + (-128.0),
    ]),
    (0x35 "O2 sensor 2 wide range: equivalence ratio and current" "o2s2_wrc" 4 => [
        "O2 sensor 2 equivalence ratio" "o2s2_wrc_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 2 current" "o2s2_wrc_ma" MilliAmpere @ 2 x 2 u * (1.0 / 256.0) + (-128.0),
    ]),
    (0x36 "O2 sensor 3 wide range: equivalence ratio and current" "o2s3_wrc" 4 => [
        "O2 sensor 3 equivalence ratio" "o2s3_wrc_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 3 current" "o2s3_wrc_ma" MilliAmpere @ 2 x 2 u * (1.0 / 256.0) + (-128.0),
    ]),
    (0x37 "O2 sensor 4 wide range: equivalence ratio and current" "o2s4_wrc" 4 => [
        "O2 sensor 4 equivalence ratio" "o2s4_wrc_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 4 current" "o2s4_wrc_ma" MilliAmpere @ 2 x 2 u * (1.0 / 256.0) + (-128.0),
    ]),
    (0x38 "O2 sensor 5 wide range: equivalence ratio and current" "o2s5_wrc" 4 => [
        "O2 sensor 5 equivalence ratio" "o2s5_wrc_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 5 current" "o2s5_wrc_ma" MilliAmpere @ 2 x 2 u * (1.0 / 256.0) + (-128.0),
    ]),
    (0x39 "O2 sensor 6 wide range: equivalence ratio and current" "o2s6_wrc" 4 => [
        "O2 sensor 6 equivalence ratio" "o2s6_wrc_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 6 current" "o2s6_wrc_ma" MilliAmpere @ 2 x 2 u * (1.0 / 256.0) + (-128.0),
    ]),
    (0x3A "O2 sensor 7 wide range: equivalence ratio and current" "o2s7_wrc" 4 => [
        "O2 sensor 7 equivalence ratio" "o2s7_wrc_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 7 current" "o2s7_wrc_ma" MilliAmpere @ 2 x 2 u * (1.0 / 256.0) + (-128.0),
    ]),
    (0x3B "O2 sensor 8 wide range: equivalence ratio and current" "o2s8_wrc" 4 => [
        "O2 sensor 8 equivalence ratio" "o2s8_wrc_lambda" None @ 0 x 2 u * (2.0 / 65536.0) + (0.0),
        "O2 sensor 8 current" "o2s8_wrc_ma" MilliAmpere @ 2 x 2 u * (1.0 / 256.0) + (-128.0),
    ]),
    (0x3C "Catalyst temperature bank 1 sensor 1" "cat_b1s1" 2 =>
        Celsius @ 0 x 2 u * (0.1) + (-40.0)),
    (0x3D "Catalyst temperature bank 2 sensor 1" "cat_b2s1" 2 =>
        Celsius @ 0 x 2 u * (0.1) + (-40.0)),
    (0x3E "Catalyst temperature bank 1 sensor 2" "cat_b1s2" 2 =>
        Celsius @ 0 x 2 u * (0.1) + (-40.0)),
    (0x3F "Catalyst temperature bank 2 sensor 2" "cat_b2s2" 2 =>
        Celsius @ 0 x 2 u * (0.1) + (-40.0)),
    (0x40 "PIDs supported [41-60]" "pids_40" 4 => Supported),
    (0x41 "Monitor status this drive cycle" "drive_cycle" 4 => DriveCycle),
    (0x42 "Control module voltage" "voltage" 2 => Volt @ 0 x 2 u * (0.001) + (0.0)),
    (0x43 "Absolute load value" "abs_load" 2 => Percent @ 0 x 2 u * (100.0 / 255.0) + (0.0)),
    (0x44 "Commanded equivalence ratio" "lambda" 2 => None @ 0 x 2 u * (2.0 / 65536.0) + (0.0)),
    (0x45 "Relative throttle position" "rel_throttle" 1 =>
        Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x46 "Ambient air temperature" "ambient" 1 => Celsius @ 0 x 1 u * (1.0) + (-40.0)),
    (0x47 "Absolute throttle position B" "throttle_b" 1 =>
        Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x48 "Absolute throttle position C" "throttle_c" 1 =>
        Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x49 "Accelerator pedal position D" "pedal_d" 1 =>
        Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x4A "Accelerator pedal position E" "pedal_e" 1 =>
        Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x4B "Accelerator pedal position F" "pedal_f" 1 =>
        Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x4C "Commanded throttle actuator" "throttle_cmd" 1 =>
        Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x4D "Time run with MIL on" "mil_time" 2 => Minute @ 0 x 2 u * (1.0) + (0.0)),
    (0x4E "Time since DTCs cleared" "clr_time" 2 => Minute @ 0 x 2 u * (1.0) + (0.0)),
    (0x4F "Maximum values: equivalence ratio, O2 voltage, O2 current, MAP" "max_values" 4 => [
        "Maximum equivalence ratio" "max_lambda" None @ 0 x 1 u * (1.0) + (0.0),
        "Maximum O2 sensor voltage" "max_o2_v" Volt @ 1 x 1 u * (1.0) + (0.0),
        "Maximum O2 sensor current" "max_o2_ma" MilliAmpere @ 2 x 1 u * (1.0) + (0.0),
        "Maximum intake manifold pressure" "max_map" KiloPascal @ 3 x 1 u * (10.0) + (0.0),
    ]),
    (0x50 "Maximum mass air flow rate" "max_maf" 4 => GramsPerSecond @ 0 x 1 u * (10.0) + (0.0)),
    (0x51 "Fuel type" "fuel_type" 1 => FuelType),
    (0x52 "Ethanol fuel percentage" "ethanol" 1 => Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x53 "Absolute evap system vapour pressure" "evap_abs" 2 =>
        KiloPascal @ 0 x 2 u * (1.0 / 200.0) + (0.0)),
    (0x54 "Evap system vapour pressure (wide range)" "evap_wide" 2 =>
        Pascal @ 0 x 2 i * (1.0) + (0.0)),
    (0x55 "Short term secondary O2 sensor trim, banks 1 and 3" "st2_b13" 2 => [
        "Short term secondary O2 trim bank 1" "st2_b13_b1"
            Percent @ 0 x 1 u * (100.0 / 128.0) + (-100.0),
        "Short term secondary O2 trim bank 3" "st2_b13_b3"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x56 "Long term secondary O2 sensor trim, banks 1 and 3" "lt2_b13" 2 => [
        "Long term secondary O2 trim bank 1" "lt2_b13_b1"
            Percent @ 0 x 1 u * (100.0 / 128.0) + (-100.0),
        "Long term secondary O2 trim bank 3" "lt2_b13_b3"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x57 "Short term secondary O2 sensor trim, banks 2 and 4" "st2_b24" 2 => [
        "Short term secondary O2 trim bank 2" "st2_b24_b2"
            Percent @ 0 x 1 u * (100.0 / 128.0) + (-100.0),
        "Short term secondary O2 trim bank 4" "st2_b24_b4"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x58 "Long term secondary O2 sensor trim, banks 2 and 4" "lt2_b24" 2 => [
        "Long term secondary O2 trim bank 2" "lt2_b24_b2"
            Percent @ 0 x 1 u * (100.0 / 128.0) + (-100.0),
        "Long term secondary O2 trim bank 4" "lt2_b24_b4"
            Percent @ 1 x 1 u * (100.0 / 128.0) + (-100.0),
    ]),
    (0x59 "Fuel rail absolute pressure" "rail_abs" 2 => KiloPascal @ 0 x 2 u * (10.0) + (0.0)),
    (0x5A "Relative accelerator pedal position" "rel_pedal" 1 =>
        Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x5B "Hybrid battery pack remaining life" "hybrid_battery" 1 =>
        Percent @ 0 x 1 u * (100.0 / 255.0) + (0.0)),
    (0x5C "Engine oil temperature" "oil_temp" 1 => Celsius @ 0 x 1 u * (1.0) + (-40.0)),
    (0x5D "Fuel injection timing" "injection_timing" 2 =>
        Degree @ 0 x 2 u * (1.0 / 128.0) + (-210.0)),
    (0x5E "Engine fuel rate" "fuel_rate" 2 => LitresPerHour @ 0 x 2 u * (0.05) + (0.0)),
    (0x60 "PIDs supported [61-80]" "pids_60" 4 => Supported),
    (0x61 "Driver demand engine percent torque" "demand_torque" 1 => [
        "Driver demand engine torque" "demand_torque" Percent @ 0 x 1 u * (1.0) + (-125.0),
    ]),
    (0x62 "Actual engine percent torque" "torque" 1 => [
        "Actual engine torque" "torque" Percent @ 0 x 1 u * (1.0) + (-125.0),
    ]),
    (0x63 "Engine reference torque" "ref_torque" 2 => NewtonMetre @ 0 x 2 u * (1.0) + (0.0)),
    (0x80 "PIDs supported [81-A0]" "pids_80" 4 => Supported),
    (0xA0 "PIDs supported [A1-C0]" "pids_a0" 4 => Supported),
    (0xA6 "Odometer" "odometer" 4 => Kilometre @ 0 x 4 u * (0.1) + (0.0)),
    (0xC0 "PIDs supported [C1-E0]" "pids_c0" 4 => Supported),
    (0xE0 "PIDs supported [E1-100]" "pids_e0" 4 => Supported),
};
