#!/usr/bin/env python3
"""A minimal kuksa.val.v2 server for tests where the real databroker is not built: it answers
GetServerInfo, PublishValue, GetValue and ListMetadata for the sensors of one VSS release JSON, with the
broker's documented error codes (NOT_FOUND for a path not in the catalogue, INVALID_ARGUMENT for a value
of another datatype, UNAUTHENTICATED without the expected bearer token). Its messages come from
kuksa-client's generated kuksa.val.v2 stubs, so a client that talks to it speaks the protocol as the Kuksa
project generated it, independent of navd's hand-written prost messages. It is not the broker: the real
one is tested in ecu/navd/tests/vss_broker.rs.

usage: vss_stub_broker.py VSS_JSON [--token TOKEN] [--port PORT]
Prints "listening on 127.0.0.1:PORT" and serves until killed.
"""
import argparse
import json
import sys
from concurrent import futures

import grpc
from kuksa.val.v2 import types_pb2, val_pb2, val_pb2_grpc

KIND = {"float": "float", "double": "double", "uint32": "uint32", "string": "string", "boolean": "bool"}


def sensors(tree, prefix=""):
    for name, node in tree.items():
        path = f"{prefix}{name}"
        if node.get("type") == "branch":
            yield from sensors(node.get("children", {}), path + ".")
        elif node.get("type") == "sensor":
            yield path, node


class Val(val_pb2_grpc.VALServicer):
    def __init__(self, catalogue, token):
        self.catalogue, self.token, self.values = catalogue, token, {}

    def _auth(self, context):
        if self.token is None:
            return
        md = dict(context.invocation_metadata())
        if md.get("authorization") != f"Bearer {self.token}":
            context.abort(grpc.StatusCode.UNAUTHENTICATED, "no or wrong bearer token")

    def GetServerInfo(self, request, context):
        self._auth(context)
        return val_pb2.GetServerInfoResponse(name="vss_stub_broker", version="0", commit_hash="")

    def PublishValue(self, request, context):
        self._auth(context)
        path = request.signal_id.path
        node = self.catalogue.get(path)
        if node is None:
            context.abort(grpc.StatusCode.NOT_FOUND, f"{path} is not in the catalogue")
        kind = request.data_point.value.WhichOneof("typed_value")
        if kind != KIND.get(node["datatype"]):
            context.abort(grpc.StatusCode.INVALID_ARGUMENT, f"{path} is {node['datatype']}, not {kind}")
        self.values[path] = request.data_point
        return val_pb2.PublishValueResponse()

    def GetValue(self, request, context):
        path = request.signal_id.path
        if path not in self.catalogue:
            context.abort(grpc.StatusCode.NOT_FOUND, path)
        dp = self.values.get(path)
        return val_pb2.GetValueResponse(data_point=dp) if dp is not None else val_pb2.GetValueResponse()

    def ListMetadata(self, request, context):
        node = self.catalogue.get(request.root)
        if node is None:
            context.abort(grpc.StatusCode.NOT_FOUND, request.root)
        dt = types_pb2.DataType.Value("DATA_TYPE_" + node["datatype"].upper().replace("BOOLEAN", "BOOLEAN"))
        md = types_pb2.Metadata(path=request.root, data_type=dt, entry_type=types_pb2.ENTRY_TYPE_SENSOR, unit=node.get("unit", ""))
        return val_pb2.ListMetadataResponse(metadata=[md])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("vss_json")
    ap.add_argument("--token")
    ap.add_argument("--port", type=int, default=0)
    a = ap.parse_args()
    catalogue = dict(sensors(json.load(open(a.vss_json))))
    server = grpc.server(futures.ThreadPoolExecutor(max_workers=4))
    val_pb2_grpc.add_VALServicer_to_server(Val(catalogue, a.token), server)
    port = server.add_insecure_port(f"127.0.0.1:{a.port}")
    server.start()
    print(f"listening on 127.0.0.1:{port}", flush=True)
    server.wait_for_termination()
    return 0


if __name__ == "__main__":
    sys.exit(main())
