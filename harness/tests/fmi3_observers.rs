//! The observers' forms of FMI 3.0 values, arrays included (no Reference FMU has an
//! array, so the observers are fed points by hand): CSV cells, MCAP JSON messages
//! and schema, and the protobuf schema and wire format, against prost's encoders.

use std::io::Cursor;
use std::path::Path;

use harness::import::Value;
use harness::observer::{
    Encoding, Observer, Point, RunEnd, RunSetup, instance_json_schema, instance_protobuf_schema,
};
use harness::scenario::TimeGrid;
use harness::{CsvWriter, McapWriter, ModelDescription};
use prost::Message as _;
use prost_types::FileDescriptorSet;
use prost_types::field_descriptor_proto::{Label, Type};

const XML: &str = r#"<fmiModelDescription fmiVersion="3.0" modelName="Arrays" instantiationToken="{t}">
  <CoSimulation modelIdentifier="Arrays"/>
  <ModelVariables>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3"/>
    <Float64 name="u" valueReference="2" causality="input" start="1 2 3"><Dimension valueReference="1"/></Float64>
    <Int8 name="m" valueReference="3" causality="output"><Dimension start="2"/><Dimension start="2"/></Int8>
    <UInt64 name="big" valueReference="4" causality="output"/>
    <Binary name="b" valueReference="5" causality="output"/>
    <String name="s" valueReference="6" causality="output"><Dimension start="2"/></String>
    <Float32 name="f" valueReference="7" causality="output"/>
    <Boolean name="flags" valueReference="8" causality="output"><Dimension start="2"/></Boolean>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;

fn model() -> ModelDescription {
    ModelDescription::parse(Path::new("arrays.fmu"), XML).unwrap()
}

fn setup() -> RunSetup {
    let md = model();
    // Every variable but the structural parameter, as the master records them.
    let mut setup = RunSetup::for_instance("a", md, TimeGrid::regular(0, 500_000_000, 1));
    setup.instances[0].recorded = (1..8).collect();
    setup
}

fn values() -> Vec<Value> {
    vec![
        Value::Array(vec![
            Value::Real(0.5),
            Value::Real(-1e-300),
            Value::Real(3.0),
        ]),
        Value::Array(vec![
            Value::Int8(-128),
            Value::Int8(127),
            Value::Int8(0),
            Value::Int8(-1),
        ]),
        Value::UInt64(u64::MAX),
        Value::Binary(vec![0x00, 0xab, 0xff]),
        Value::Array(vec![Value::String("x y".into()), Value::String("z".into())]),
        Value::Float32(0.1),
        Value::Array(vec![Value::Boolean(true), Value::Boolean(false)]),
    ]
}

fn feed(observer: &mut dyn Observer) {
    let setup = setup();
    observer.start(&setup).unwrap();
    let record = vec![values()];
    observer
        .record(&Point {
            index: 0,
            time_ns: 0,
            values: &record,
        })
        .unwrap();
    observer
        .finish(&RunEnd {
            reason: harness::observer::EndReason::Completed,
            points: 1,
            last_time_ns: Some(0),
        })
        .unwrap();
}

#[test]
fn csv_writes_an_array_as_one_cell_of_space_separated_elements() {
    let mut csv = CsvWriter::new(Vec::new(), Path::new("a.csv"));
    feed(&mut csv);
    let text = String::from_utf8(csv.into_inner().unwrap()).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,a.u,a.m,a.big,a.b,a.s,a.f,a.flags"));
    assert_eq!(
        lines.next(),
        Some("0,0.5 -1e-300 3.0,-128 127 0 -1,18446744073709551615,00abff,x y z,0.1,true false")
    );
}

#[test]
fn mcap_json_writes_arrays_as_arrays_and_64_bit_integers_exactly() {
    let mut out = Cursor::new(Vec::new());
    {
        let mut mcap = McapWriter::new(&mut out, Path::new("a.mcap")).unwrap();
        feed(&mut mcap);
    }
    let bytes = out.into_inner();
    let messages: Vec<_> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/a")
        .collect();
    assert_eq!(messages.len(), 1);
    let json: serde_json::Value = serde_json::from_slice(&messages[0].data).unwrap();
    assert_eq!(json["u"], serde_json::json!([0.5, -1e-300, 3.0]));
    assert_eq!(json["m"], serde_json::json!([-128, 127, 0, -1]));
    assert_eq!(json["big"].as_u64(), Some(u64::MAX));
    assert_eq!(json["b"], "00abff");
    assert_eq!(json["s"], serde_json::json!(["x y", "z"]));
    assert_eq!(json["f"].as_f64().map(|v| v as f32), Some(0.1f32));
    assert_eq!(json["flags"], serde_json::json!([true, false]));

    let md = model();
    let schema: serde_json::Value =
        serde_json::from_str(&instance_json_schema(&md, md.variables[1..].iter())).unwrap();
    let u = &schema["properties"]["u"];
    assert_eq!(u["type"], "array");
    assert_eq!(u["items"]["type"], "number");
    assert_eq!(u["fmiType"], "Float64");
    assert_eq!(u["fmiDimensions"], serde_json::json!(["n"]));
    let m = &schema["properties"]["m"];
    assert_eq!(m["items"]["minimum"], -128);
    assert_eq!(m["fmiDimensions"], serde_json::json!([2, 2]));
    assert_eq!(schema["properties"]["b"]["contentEncoding"], "base16");
    assert_eq!(schema["properties"]["f"]["fmiType"], "Float32");
}

#[test]
fn protobuf_maps_fmi3_types_to_their_scalars_and_arrays_to_repeated_fields() {
    let md = model();
    let (_, data) = instance_protobuf_schema(&md, md.variables[1..].iter());
    let set = FileDescriptorSet::decode(data.as_slice()).unwrap();
    let fields: Vec<(&str, Label, Type)> = set.file[0].message_type[0]
        .field
        .iter()
        .map(|f| (f.name(), f.label(), f.r#type()))
        .collect();
    assert_eq!(
        fields,
        [
            ("u", Label::Repeated, Type::Double),
            ("m", Label::Repeated, Type::Int32),
            ("big", Label::Optional, Type::Uint64),
            ("b", Label::Optional, Type::Bytes),
            ("s", Label::Repeated, Type::String),
            ("f", Label::Optional, Type::Float),
            ("flags", Label::Repeated, Type::Bool),
        ]
    );

    let mut out = Cursor::new(Vec::new());
    {
        let mut mcap =
            McapWriter::with_encoding(&mut out, Path::new("a.mcap"), Encoding::Protobuf).unwrap();
        feed(&mut mcap);
    }
    let bytes = out.into_inner();
    let message = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .find(|m| m.channel.topic == "/a")
        .unwrap();
    // prost's own encoders (packed numbers, as proto3 writes repeated scalars).
    let mut expected = Vec::new();
    prost::encoding::double::encode_packed(1, &[0.5, -1e-300, 3.0], &mut expected);
    prost::encoding::int32::encode_packed(2, &[-128, 127, 0, -1], &mut expected);
    prost::encoding::uint64::encode(3, &u64::MAX, &mut expected);
    prost::encoding::bytes::encode(4, &vec![0x00u8, 0xab, 0xff], &mut expected);
    prost::encoding::string::encode_repeated(
        5,
        &["x y".to_string(), "z".to_string()],
        &mut expected,
    );
    prost::encoding::float::encode(6, &0.1f32, &mut expected);
    prost::encoding::bool::encode_packed(7, &[true, false], &mut expected);
    assert_eq!(&message.data[..], &expected[..]);
}
