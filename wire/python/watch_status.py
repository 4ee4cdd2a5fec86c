#!/usr/bin/env python3
"""Watch kitfleet cell status from Python: eclipse-zenoh plus protobuf code generated from
wire/proto/kitfleet.proto. Prints one JSON line per CellStatus received.

    pip install eclipse-zenoh==1.10.2 grpcio-tools
    python3 wire/python/watch_status.py --connect tcp/127.0.0.1:7447 --fleet default

A secured fleet (`kitfleet keys init`, the default of `kitfleet demo`) lets in only a client
with a certificate from its CA; a monitor's is read-only:

    python3 wire/python/watch_status.py --connect tls/127.0.0.1:7447 --fleet default \
        --keys DIR --identity monitor/watch
"""

import argparse
import importlib
import json
import os
import sys
import tempfile

from grpc_tools import protoc

PROTO_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "proto")


def load_messages(out_dir):
    """Compile kitfleet.proto into out_dir and import the generated module."""
    include = os.path.join(os.path.dirname(protoc.__file__), "_proto")
    status = protoc.main([
        "protoc",
        f"-I{PROTO_DIR}",
        f"-I{include}",
        f"--python_out={out_dir}",
        os.path.join(PROTO_DIR, "kitfleet.proto"),
    ])
    if status != 0:
        sys.exit(f"protoc failed on kitfleet.proto ({status})")
    sys.path.insert(0, out_dir)
    return importlib.import_module("kitfleet_pb2")


def secure(config, keys, identity):
    """Mutual TLS as `identity`: its certificate and key, and the fleet's CA."""
    mine = os.path.join(keys, *identity.split("/"))
    tls = {
        "root_ca_certificate": os.path.join(keys, "ca.pem"),
        "connect_certificate": os.path.join(mine, "cert.pem"),
        "connect_private_key": os.path.join(mine, "key.pem"),
        "enable_mtls": True,
        "verify_name_on_connect": True,
    }
    for name, value in tls.items():
        config.insert_json5(f"transport/link/tls/{name}", json.dumps(value))
    config.insert_json5("mode", json.dumps("client"))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", action="append", default=[], help="Zenoh endpoint")
    parser.add_argument("--fleet", default="default")
    parser.add_argument("--count", type=int, default=0, help="exit after N messages (0: never)")
    parser.add_argument("--keys", help="the fleet's keys directory: mutual TLS")
    parser.add_argument("--identity", default="monitor/watch", help="who, in --keys")
    args = parser.parse_args()

    import zenoh

    with tempfile.TemporaryDirectory() as out_dir:
        pb = load_messages(out_dir)
        config = zenoh.Config()
        config.insert_json5("mode", json.dumps("peer"))
        connect = args.connect
        if args.keys:
            secure(config, args.keys, args.identity)
            # kitfleet's secured links are TLS on the endpoints' addresses.
            connect = ["tls/" + e.removeprefix("tcp/") for e in connect]
        config.insert_json5("connect/endpoints", json.dumps(connect))
        config.insert_json5("listen/endpoints", json.dumps([]))
        config.insert_json5("scouting/multicast/enabled", "false")
        key = f"kitfleet/{args.fleet}/cells/*/status"
        seen = 0
        with zenoh.open(config) as session:
            subscriber = session.declare_subscriber(key)
            print(json.dumps({"subscribed": key}), flush=True)
            for sample in subscriber:
                status = pb.CellStatus()
                status.ParseFromString(sample.payload.to_bytes())
                print(json.dumps({
                    "key": str(sample.key_expr),
                    "cell": status.cell,
                    "state": pb.CellState.Name(status.state),
                    "kits_built": status.kits_built,
                }), flush=True)
                seen += 1
                if args.count and seen >= args.count:
                    break
            subscriber.undeclare()


if __name__ == "__main__":
    main()
