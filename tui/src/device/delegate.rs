//! Devices that are a J1979 vehicle plus something of their own (the simulator's crank
//! stream, a recording's misfire snapshots) keep a [`super::service_vehicle::ServiceVehicle`]
//! inside and hand it the SAE J1979 services 01-09 ([`crate::vehicle::Vehicle`]'s identity,
//! overview, DTC, freeze frame, PID and Mode 06 methods) with [`delegate_j1979!`].

/// Inside an `impl Vehicle for X`: the J1979 read methods (identity, overview, dtcs,
/// freeze_frames, supported_pids, read_pids, mode06, modules) handed to the field named `$inner`.
/// The methods a device does its own way (clearing, misfire, tooth events) stay written out.
macro_rules! delegate_j1979 {
    ($inner:ident) => {
        fn identity(&mut self) -> Result<$crate::vehicle::Identity, $crate::vehicle::VehicleError> {
            self.$inner.identity()
        }
        fn overview(&mut self) -> Result<$crate::vehicle::Overview, $crate::vehicle::VehicleError> {
            self.$inner.overview()
        }
        fn dtcs(
            &mut self,
            kinds: &[$crate::vehicle::DtcKind],
        ) -> Result<Vec<$crate::vehicle::EcuDtcs>, $crate::vehicle::VehicleError> {
            self.$inner.dtcs(kinds)
        }
        fn freeze_frames(
            &mut self,
        ) -> Result<Vec<$crate::vehicle::FreezeFrame>, $crate::vehicle::VehicleError> {
            self.$inner.freeze_frames()
        }
        fn supported_pids(
            &mut self,
        ) -> Result<Vec<$crate::pid::Pid>, $crate::vehicle::VehicleError> {
            self.$inner.supported_pids()
        }
        fn read_pids(
            &mut self,
            pids: &[$crate::pid::Pid],
        ) -> Result<Vec<$crate::vehicle::LiveValue>, $crate::vehicle::VehicleError> {
            self.$inner.read_pids(pids)
        }
        fn mode06(
            &mut self,
        ) -> Result<Vec<$crate::vehicle::Mode06Result>, $crate::vehicle::VehicleError> {
            self.$inner.mode06()
        }
        fn modules(&mut self) -> Result<obd_uds::scan::ScanReport, $crate::vehicle::VehicleError> {
            self.$inner.modules()
        }
    };
}

pub(crate) use delegate_j1979;
