//! A [`Transport`] wrapper that records every request and reply of any transport.

use obd_service::{EcuReply, Framing, Transport, TransportError};

use crate::recorder::Recorder;

/// Wraps a transport and records each exchange: the request line before it is sent, the
/// response line (replies or typed error) when the inner transport returns. The replies
/// are passed on unchanged; a failing recording never fails the request (see
/// [`Recorder::health`]).
#[derive(Debug)]
pub struct RecordingTransport<T: Transport> {
    inner: T,
    recorder: Recorder,
}

impl<T: Transport> RecordingTransport<T> {
    /// Record `inner`'s exchanges with `recorder` (a clone; keep yours for values, misfire
    /// data and notes).
    pub fn new(inner: T, recorder: Recorder) -> Self {
        RecordingTransport { inner, recorder }
    }

    /// The recorder.
    pub fn recorder(&self) -> &Recorder {
        &self.recorder
    }

    /// The wrapped transport.
    pub fn inner_mut(&mut self) -> &mut T {
        &mut self.inner
    }

    /// Give back the wrapped transport.
    pub fn into_inner(self) -> T {
        self.inner
    }
}

impl<T: Transport> Transport for RecordingTransport<T> {
    fn request(&mut self, req: &[u8]) -> Result<Vec<EcuReply>, TransportError> {
        let pending = self.recorder.request(req);
        let outcome = self.inner.request(req);
        self.recorder.response(pending, &outcome);
        outcome
    }

    fn framing(&self) -> Framing {
        self.inner.framing()
    }

    fn request_physical(
        &mut self,
        target: obd_service::PhysicalTarget,
        req: &[u8],
    ) -> Result<Vec<EcuReply>, TransportError> {
        self.inner.request_physical(target, req)
    }

    fn end_physical(&mut self) -> Result<(), TransportError> {
        self.inner.end_physical()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn send<T: Send>() {}
    fn sync<T: Sync>() {}

    /// The backends hand out `Box<dyn Transport + Send>` and the TUI runs I/O on a worker
    /// thread: the wrapper, the replay and the recorder must cross threads.
    #[test]
    fn wrappers_are_send() {
        send::<RecordingTransport<Box<dyn Transport + Send>>>();
        send::<crate::ReplayTransport>();
        send::<Recorder>();
        sync::<Recorder>();
    }
}
