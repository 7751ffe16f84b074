//! The few `kuksa.val.v2` messages navd sends and reads, written by hand with prost derive from the
//! protocol's facts (package `kuksa.val.v2`, service `VAL`, field names and numbers as the databroker's
//! `proto/kuksa/val/v2/{val,types}.proto` define them). Nothing is generated from, or copied out of, the
//! broker's sources, so the workspace builds without them; `tests/vss_broker.rs` checks the wire format
//! against the real broker.

/// `google.protobuf.Timestamp`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Timestamp {
    /// Seconds since 1970-01-01T00:00:00Z.
    #[prost(int64, tag = "1")]
    pub seconds: i64,
    /// Nanoseconds in the second, [0, 1e9).
    #[prost(int32, tag = "2")]
    pub nanos: i32,
}

impl Timestamp {
    /// From integer nanoseconds since 1970 (negative times round towards minus infinity, as the type wants).
    pub fn from_ns(t_ns: i64) -> Self {
        let nanos = t_ns.rem_euclid(1_000_000_000);
        Self { seconds: t_ns.div_euclid(1_000_000_000), nanos: nanos as i32 }
    }
}

/// `Value`: one typed value (only the scalar members navd uses).
#[derive(Clone, PartialEq, prost::Message)]
pub struct Value {
    /// The value.
    #[prost(oneof = "Typed", tags = "11, 12, 15, 17, 18")]
    pub typed_value: Option<Typed>,
}

/// `Value.typed_value`.
#[derive(Clone, PartialEq, prost::Oneof)]
pub enum Typed {
    /// `string` (11).
    #[prost(string, tag = "11")]
    String(String),
    /// `bool` (12).
    #[prost(bool, tag = "12")]
    Bool(bool),
    /// `uint32` (15).
    #[prost(uint32, tag = "15")]
    Uint32(u32),
    /// `float` (17).
    #[prost(float, tag = "17")]
    Float(f32),
    /// `double` (18).
    #[prost(double, tag = "18")]
    Double(f64),
}

/// `Datapoint`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Datapoint {
    /// When the value was valid.
    #[prost(message, optional, tag = "1")]
    pub timestamp: Option<Timestamp>,
    /// The value.
    #[prost(message, optional, tag = "2")]
    pub value: Option<Value>,
}

/// `SignalID`: a signal by its VSS path (navd does not use numeric ids).
#[derive(Clone, PartialEq, prost::Message)]
pub struct SignalId {
    /// The signal.
    #[prost(oneof = "Signal", tags = "1, 2")]
    pub signal: Option<Signal>,
}

/// `SignalID.signal`.
#[derive(Clone, PartialEq, prost::Oneof)]
pub enum Signal {
    /// `id` (1).
    #[prost(int32, tag = "1")]
    Id(i32),
    /// `path` (2).
    #[prost(string, tag = "2")]
    Path(String),
}

/// `PublishValueRequest`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct PublishValueRequest {
    /// Which signal.
    #[prost(message, optional, tag = "1")]
    pub signal_id: Option<SignalId>,
    /// Its new value.
    #[prost(message, optional, tag = "2")]
    pub data_point: Option<Datapoint>,
}

/// `PublishValueResponse` (empty).
#[derive(Clone, PartialEq, prost::Message)]
pub struct PublishValueResponse {}

/// `GetServerInfoRequest` (empty).
#[derive(Clone, PartialEq, prost::Message)]
pub struct GetServerInfoRequest {}

/// `GetServerInfoResponse`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct GetServerInfoResponse {
    /// Server name.
    #[prost(string, tag = "1")]
    pub name: String,
    /// Server version.
    #[prost(string, tag = "2")]
    pub version: String,
    /// The commit it was built from.
    #[prost(string, tag = "3")]
    pub commit_hash: String,
}

/// gRPC method paths of `kuksa.val.v2.VAL`.
pub const PUBLISH_VALUE: &str = "/kuksa.val.v2.VAL/PublishValue";
/// See [`PUBLISH_VALUE`].
pub const GET_SERVER_INFO: &str = "/kuksa.val.v2.VAL/GetServerInfo";
