"""Reads a stochz event log (OUT/record.bin, docs/RECORD.md) with the Python
standard library only: an independent reader of the documented format for
the tests (the viewer itself is fed by `stochz view`, which uses the C++ one)."""
import array
import json
import struct
import sys

MAGIC = b"STOCHZRC"
_TYPES = {"u8": "B", "u16": "H", "u32": "I", "u64": "Q"}


class RecordLog:
    def __init__(self, path):
        with open(path, "rb") as f:
            data = f.read()
        if data[:8] != MAGIC or data[-8:] != MAGIC:
            raise ValueError(f"{path}: not a stochz record")
        (self.version,) = struct.unpack_from("<I", data, 8)
        foff, fbytes = struct.unpack_from("<QQ", data, len(data) - 24)
        self.footer = json.loads(data[foff:foff + fbytes].decode("utf-8"))
        self.frame = self.footer["frame"]
        self.enums = self.footer["enums"]
        self.time_unit_ps = self.footer["time_unit_ps"]
        self.tables = {}
        for name, t in self.footer["tables"].items():
            cols = {}
            for k, c in enumerate(t["columns"]):
                code = _TYPES[c["type"]]
                a = array.array(code)
                assert a.itemsize == struct.calcsize(code)
                for b in t["batches"]:
                    off = b["offsets"][k]
                    a.frombytes(data[off:off + b["rows"] * a.itemsize])
                if sys.byteorder != "little":
                    a.byteswap()
                assert len(a) == t["rows"], (name, c["name"])
                cols[c["name"]] = a
            self.tables[name] = cols

    def rows(self, table):
        return self.footer["tables"][table]["rows"]

    def col(self, table, name):
        return self.tables[table][name]
