//! The simulated truck's engine and drive: what its parameter groups carry at a time, and
//! their 8-byte encodings in the SAE J1939-71 layouts (the inverse of
//! `obd_j1939::params`, checked against it by the tests below).
//!
//! The drive repeats every [`CYCLE_S`] seconds: idle, a pull-away to 85 km/h, a cruise with
//! a slow swell, a slow-down and idle again. Engine hours and the vehicle distance start
//! from an odometer a working truck could have and grow with the engine time and the speed.

/// Seconds of one loop of the drive.
pub const CYCLE_S: f64 = 300.0;
/// Engine hours at the start of the simulation.
pub const START_HOURS: f64 = 12_345.6;
/// Total vehicle distance at the start of the simulation, km.
pub const START_KM: f64 = 654_321.0;
/// The idle speed, rpm.
pub const IDLE_RPM: f64 = 650.0;

/// The truck's state at one moment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruckState {
    /// Engine speed, rpm (SPN 190).
    pub rpm: f64,
    /// Wheel-based vehicle speed, km/h (SPN 84).
    pub speed_km_h: f64,
    /// Actual engine percent torque, % (SPN 513).
    pub torque_percent: f64,
    /// Engine coolant temperature, °C (SPN 110).
    pub coolant_c: f64,
    /// Engine oil temperature, °C (SPN 175).
    pub oil_c: f64,
    /// Engine fuel rate, L/h (SPN 183).
    pub fuel_rate_l_h: f64,
    /// Throttle position, % (SPN 51).
    pub throttle_percent: f64,
}

/// The vehicle speed the drive profile asks for at `t` seconds, km/h.
pub fn speed_at(t: f64) -> f64 {
    let c = t.rem_euclid(CYCLE_S);
    match c {
        c if c < 20.0 => 0.0,
        c if c < 60.0 => 85.0 * (c - 20.0) / 40.0,
        c if c < 240.0 => 85.0 + 3.0 * ((c - 60.0) / 30.0).sin(),
        c if c < 270.0 => 85.0 * (270.0 - c) / 30.0,
        _ => 0.0,
    }
}

/// The state at `t` seconds after the simulation started; `hot` runs the coolant above its
/// warning limit (the fault scenario's SPN 110 FMI 0).
pub fn state_at(t: f64, hot: bool) -> TruckState {
    let v = speed_at(t);
    let accelerating = speed_at(t + 1.0) > v + 0.5;
    // Top gear: about 16 rpm per km/h; idle below.
    let rpm = (v * 16.5).max(IDLE_RPM);
    let torque = if v < 1.0 {
        8.0
    } else if accelerating {
        85.0
    } else {
        38.0 + (v - 85.0) * 2.0
    };
    let warm = 88.0 - 28.0 * (-t / 400.0).exp();
    let coolant = if hot { warm + 17.0 } else { warm };
    let fuel = 2.2 + 0.00021 * rpm * torque.max(0.0);
    TruckState {
        rpm,
        speed_km_h: v,
        torque_percent: torque,
        coolant_c: coolant,
        oil_c: coolant + 6.0,
        fuel_rate_l_h: fuel,
        throttle_percent: (torque * 0.9).clamp(0.0, 100.0),
    }
}

fn raw(value: f64, scale: f64, offset: f64, max: f64) -> f64 {
    ((value - offset) / scale).round().clamp(0.0, max)
}

fn u8_raw(value: f64, scale: f64, offset: f64) -> u8 {
    // 0xFB is the top of the valid range (SAE J1939-71 §5.1.4: 0xFE error, 0xFF n/a).
    raw(value, scale, offset, 250.0) as u8
}

fn u16_raw(value: f64, scale: f64, offset: f64) -> [u8; 2] {
    (raw(value, scale, offset, 64_255.0) as u16).to_le_bytes()
}

fn u32_raw(value: f64, scale: f64, offset: f64) -> [u8; 4] {
    (raw(value, scale, offset, 4_211_081_215.0) as u32).to_le_bytes()
}

/// EEC1, PGN 61444 (SAE J1939-71, electronic engine controller 1): torque mode, demand and
/// actual torque, engine speed, the controlling source address (the engine itself).
pub fn eec1(s: &TruckState) -> [u8; 8] {
    let torque = u8_raw(s.torque_percent, 1.0, -125.0);
    let speed = u16_raw(s.rpm, 0.125, 0.0);
    [
        0xF0, // torque mode 0: low idle governor / no request
        torque, torque, speed[0], speed[1], 0x00, 0xFF, torque,
    ]
}

/// ET1, PGN 65262 (SAE J1939-71, engine temperature 1): coolant, fuel and oil temperature;
/// the turbo oil and intercooler temperatures are not available (0xFF).
pub fn et1(s: &TruckState) -> [u8; 8] {
    let oil = u16_raw(s.oil_c, 0.03125, -273.0);
    [
        u8_raw(s.coolant_c, 1.0, -40.0),
        u8_raw(s.coolant_c - 25.0, 1.0, -40.0),
        oil[0],
        oil[1],
        0xFF,
        0xFF,
        0xFF,
        0xFF,
    ]
}

/// HOURS, PGN 65253 (SAE J1939-71, engine hours, revolutions): total hours and total
/// revolutions.
pub fn hours(total_h: f64, revolutions: f64) -> [u8; 8] {
    let h = u32_raw(total_h, 0.05, 0.0);
    let r = u32_raw(revolutions, 1000.0, 0.0);
    [h[0], h[1], h[2], h[3], r[0], r[1], r[2], r[3]]
}

/// VD, PGN 65248 (SAE J1939-71, vehicle distance): trip and total distance.
pub fn vehicle_distance(trip_km: f64, total_km: f64) -> [u8; 8] {
    let t = u32_raw(trip_km, 0.125, 0.0);
    let d = u32_raw(total_km, 0.125, 0.0);
    [t[0], t[1], t[2], t[3], d[0], d[1], d[2], d[3]]
}

/// LFE, PGN 65266 (SAE J1939-71, fuel economy (liquid)): fuel rate, instantaneous and
/// average economy, throttle position.
pub fn fuel_economy(s: &TruckState, average_km_l: f64) -> [u8; 8] {
    let rate = u16_raw(s.fuel_rate_l_h, 0.05, 0.0);
    let inst = if s.fuel_rate_l_h > 0.0 {
        s.speed_km_h / s.fuel_rate_l_h
    } else {
        0.0
    };
    let i = u16_raw(inst, 1.0 / 512.0, 0.0);
    let a = u16_raw(average_km_l, 1.0 / 512.0, 0.0);
    [
        rate[0],
        rate[1],
        i[0],
        i[1],
        a[0],
        a[1],
        u8_raw(s.throttle_percent, 0.4, 0.0),
        0xFF,
    ]
}

/// The running totals the truck integrates as time passes: hours, revolutions, distance,
/// fuel (for the average economy).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Odometer {
    /// Engine hours.
    pub hours: f64,
    /// Engine revolutions.
    pub revolutions: f64,
    /// Total distance, km.
    pub total_km: f64,
    /// Trip distance, km.
    pub trip_km: f64,
    /// Fuel used on the trip, L.
    pub trip_fuel_l: f64,
    t: f64,
}

impl Default for Odometer {
    fn default() -> Self {
        Odometer {
            hours: START_HOURS,
            revolutions: START_HOURS * 60.0 * 1100.0,
            total_km: START_KM,
            trip_km: 0.0,
            trip_fuel_l: 0.0,
            t: 0.0,
        }
    }
}

impl Odometer {
    /// Integrates from the last call up to `t` seconds (in steps of at most 0.1 s).
    pub fn advance_to(&mut self, t: f64, hot: bool) {
        while self.t < t {
            let dt = (t - self.t).min(0.1);
            let s = state_at(self.t, hot);
            self.hours += dt / 3600.0;
            self.revolutions += s.rpm * dt / 60.0;
            self.total_km += s.speed_km_h * dt / 3600.0;
            self.trip_km += s.speed_km_h * dt / 3600.0;
            self.trip_fuel_l += s.fuel_rate_l_h * dt / 3600.0;
            self.t += dt;
        }
    }

    /// Average fuel economy over the trip, km/L (a long-haul figure before any distance).
    pub fn average_km_l(&self) -> f64 {
        if self.trip_fuel_l > 0.5 {
            self.trip_km / self.trip_fuel_l
        } else {
            2.9
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use obd_j1939::params::{Eec1, EngineHours, Et1, FuelEconomy, VehicleDistance};

    #[test]
    fn encodings_decode_with_the_core_to_the_state() {
        let s = state_at(100.0, false);
        let e = Eec1::decode(&eec1(&s)).unwrap();
        assert!((e.engine_speed.value().unwrap() - s.rpm).abs() <= 0.125);
        assert_eq!(e.controlling_address.value(), Some(0));
        let t = Et1::decode(&et1(&s)).unwrap();
        assert!((t.coolant_temp.value().unwrap() - s.coolant_c).abs() <= 0.5);
        assert!((t.oil_temp.value().unwrap() - s.oil_c).abs() <= 0.02);
        let h = EngineHours::decode(&hours(12_345.6, 8.1e8)).unwrap();
        assert!((h.hours.value().unwrap() - 12_345.6).abs() <= 0.025);
        let d = VehicleDistance::decode(&vehicle_distance(12.5, 654_321.0)).unwrap();
        assert_eq!(d.total_km.value(), Some(654_321.0));
        assert_eq!(d.trip_km.value(), Some(12.5));
        let f = FuelEconomy::decode(&fuel_economy(&s, 3.1)).unwrap();
        assert!((f.fuel_rate_l_h.value().unwrap() - s.fuel_rate_l_h).abs() <= 0.025);
        assert!((f.average_km_l.value().unwrap() - 3.1).abs() <= 1.0 / 512.0);
    }

    #[test]
    fn the_drive_idles_pulls_away_and_cruises() {
        assert_eq!(state_at(5.0, false).rpm, IDLE_RPM);
        assert!((state_at(120.0, false).speed_km_h - 85.0).abs() <= 3.0);
        assert!(state_at(120.0, false).rpm > 1300.0);
        assert!(state_at(2000.0, true).coolant_c > 100.0);
        let mut o = Odometer::default();
        o.advance_to(CYCLE_S, false);
        assert!(o.trip_km > 4.0 && o.trip_km < 6.0, "{}", o.trip_km);
        assert!((o.hours - START_HOURS - CYCLE_S / 3600.0).abs() < 1e-6);
    }
}
