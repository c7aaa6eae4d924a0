"""sfio: read sf's files in Python (numpy; h5py for the HDF5 ones).

    import sfio
    for f in sfio.frames("run.sf"):        # sf stream, gzip'd stream, H5MD (.h5), "-" = stdin
        f.step, f.time, f.box               # int, float, array [Lx, Ly, Lz]
        x = f["position"]                   # (n, 3) array; f.fields: every field by name
        f.units["velocity"], f.scene, f.history, f.meta("seed")
    t = sfio.read_table("profile.tsv")      # sf-bin / sf-fit / sf-predict tables, text or .h5
    t["phi"], t.columns, t.units["phi"], t.meta("phi_mean"), t.to_pandas()
    u = sfio.mdanalysis_universe("run.h5")  # an MDAnalysis Universe over an sf H5MD file

The formats are described in man pages sf-frame(5) (stream and H5MD) and
sf(7) (TABLES); man sfio(7) describes this module. Installed by `make
install` under PREFIX/share/sf/python: put that directory on PYTHONPATH.
"""
import gzip
import io
import math
import struct
import sys
import urllib.parse
import zlib

import numpy as np

__all__ = ["Frame", "Table", "frames", "read_frames", "read_table", "mdanalysis_universe", "FormatError"]

DTYPES = {"f64": "<f8", "i32": "<i4", "i64": "<i8"}
HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"
GZIP_MAGIC = b"\x1f\x8b"


class FormatError(ValueError):
    """The input is not what the sf format says (names the file and frame)."""


class Frame(dict):
    """One frame: a dict of the header values (text when raw=True; otherwise
    n, step, time, box, le_offset and shear_rate parsed), with "fields" (name ->
    numpy array, (n,) for one component and (n, c) otherwise), "units" (name ->
    unit) and "order" ((name, dtype, components) as in the file). The common
    values are also attributes: f.n, f.step, f.time, f.box, f.boundary,
    f.le_offset, f.shear_rate, f.scene, f.history, f.fields, f.units."""

    def __getattr__(self, key):
        try:
            return self[key]
        except KeyError:
            if key in ("scene", "history"):
                return None
            raise AttributeError(key) from None

    def __getitem__(self, key):
        if key not in self.keys() and key in dict.get(self, "fields", {}):
            return self["fields"][key]
        return dict.__getitem__(self, key)

    def meta(self, key, default=None):
        """a header key sf does not interpret itself (seed, sf.init.phi, ...), as text"""
        return self.get(key, default)


def _unescape(s):
    out, i = [], 0
    while i < len(s):
        c = s[i]
        if c == "\\" and i + 1 < len(s):
            i += 1
            c = {"n": "\n", "r": "\r"}.get(s[i], s[i])
        out.append(c)
        i += 1
    return "".join(out)


def _parse_header(head, raw):
    if raw:
        return head
    for key, conv in (("n", int), ("step", int), ("time", float), ("le_offset", float), ("shear_rate", float)):
        if key in head:
            head[key] = conv(head[key])
    if "box" in head:
        head["box"] = np.array([float(v) for v in head["box"].split()])
    return head


def _open_binary(path):
    if hasattr(path, "read"):
        fp = path
    elif path in (None, "-"):
        fp = sys.stdin.buffer
    else:
        fp = open(path, "rb")
    if not hasattr(fp, "peek"):
        fp = io.BufferedReader(fp)
    if fp.peek(2)[:2] == GZIP_MAGIC:
        fp = gzip.GzipFile(fileobj=fp)
    return fp


def _stream_frames(fp, name, raw):
    index = 0
    while True:
        first = fp.readline()
        if not first:
            return
        if not first.startswith(b"SFFRAME "):
            raise FormatError("%s: frame %d: not an sf stream frame (no SFFRAME line)" % (name, index))
        crc = zlib.crc32(first)
        length = len(first)
        head = Frame(fields={}, units={}, order=[])
        head["version"] = first.decode().split()[1]
        while True:
            line = fp.readline()
            if not line:
                raise FormatError("%s: frame %d: input ends inside the header" % (name, index))
            crc = zlib.crc32(line, crc)
            length += len(line)
            text = line.decode().rstrip("\n")
            if text == "end":
                break
            key, _, val = text.partition(" ")
            if key == "field":
                fname, dt, nc, unit = val.split()
                head["order"].append((fname, dt, int(nc)))
                head["units"][fname] = "" if unit == "-" else unit
            else:
                head[key] = _unescape(val)
        n = int(head["n"])
        for fname, dt, nc in head["order"]:
            size = n * nc * np.dtype(DTYPES[dt]).itemsize
            data = fp.read(size)
            if len(data) != size:
                raise FormatError("%s: frame %d: input ends inside field '%s'" % (name, index, fname))
            crc = zlib.crc32(data, crc)
            length += size
            a = np.frombuffer(data, dtype=DTYPES[dt])
            head["fields"][fname] = a.reshape(n, nc) if nc > 1 else a
        trailer = fp.read(16)
        if len(trailer) != 16:
            raise FormatError("%s: frame %d: input ends before the trailer" % (name, index))
        magic, want_crc, want_len = struct.unpack("<4sIQ", trailer)
        if magic != b"SFCK" or want_len != length or want_crc != (crc & 0xFFFFFFFF):
            raise FormatError("%s: frame %d: bad trailer (length or CRC-32 mismatch)" % (name, index))
        yield _parse_header(head, raw)
        index += 1


def _h5_text(v):
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.ndarray) and v.shape == ():
        return _h5_text(v[()])
    return v if isinstance(v, str) else str(v)


def _h5_row_text(d, k):
    """Row k of an sf text element: [F, W] bytes, UTF-8 and NUL padding
    (a row 00 01 ...: no string, None), or, from older sf, [F] strings."""
    if d.ndim == 2 and d.dtype == np.uint8:
        b = d[k].tobytes()
        if len(b) > 1 and b[0] == 0 and b[1] == 1:
            return None
        return b.split(b"\0", 1)[0].decode()
    return _h5_text(d[k])


def _h5md_frames(path, raw):
    import h5py
    with h5py.File(path, "r") as f:
        part = f["particles/all"]
        names = [k for k in part.keys() if k != "box" and isinstance(part[k], h5py.Group) and "value" in part[k]]
        pos = part["position"]
        n_frames = pos["value"].shape[0]
        extra = {}
        for key, path_ in (("boundary", "observables/sf_boundary/value"), ("le_offset", "observables/sf_le_offset/value"),
                           ("shear_rate", "observables/sf_shear_rate/value"), ("_meta", "observables/sf_meta/value"),
                           ("scene", "parameters/sf/scene/value"), ("history", "parameters/sf/history/value")):
            if path_ in f:
                extra[key] = f[path_]
        for k in range(n_frames):
            head = Frame(fields={}, units={}, order=[])
            head["n"] = str(pos["value"].shape[1])
            head["step"] = str(int(pos["step"][k]))
            head["time"] = repr(float(pos["time"][k]))
            edges = part["box/edges/value"][k]
            head["box"] = " ".join(repr(float(v)) for v in (np.diag(edges) if np.ndim(edges) == 2 else edges))
            for key in ("boundary", "le_offset", "shear_rate"):
                if key in extra:
                    head[key] = _h5_row_text(extra[key], k) if key == "boundary" else repr(float(extra[key][k]))
            if "_meta" in extra:
                for line in (_h5_row_text(extra["_meta"], k) or "").splitlines():
                    key, _, val = line.partition(" ")
                    if key:
                        head[key] = _unescape(val)
            for key in ("scene", "history"):
                if key in extra:
                    v = _h5_row_text(extra[key], k)
                    if v:
                        head[key] = v
            for link in names:  # creation order = the field order
                name = urllib.parse.unquote(link)
                v = part[link]["value"][k]
                unit = part[link]["value"].attrs.get("sf_unit", part[link]["value"].attrs.get("unit", ""))
                head["fields"][name] = np.asarray(v)
                head["units"][name] = _h5_text(unit) if unit is not None else ""
                nc = 1 if v.ndim == 1 else v.shape[1]
                head["order"].append((name, {"f": "f64", "i": "i64"}.get(v.dtype.kind, "f64"), nc))
            yield _parse_header(head, raw)


def frames(path, raw=False):
    """Yield the frames of an sf stream (gzip'd or not), an H5MD file, or
    standard input ("-"), checking every stream frame's length and CRC-32."""
    if isinstance(path, str) and path != "-":
        with open(path, "rb") as fp:
            if fp.read(8) == HDF5_MAGIC:
                yield from _h5md_frames(path, raw)
                return
    fp = _open_binary(path)
    try:
        yield from _stream_frames(fp, path if isinstance(path, str) else "<input>", raw)
    finally:
        if isinstance(path, str) and path != "-":
            fp.close()


def read_frames(path, raw=False):
    """All frames as a list."""
    return list(frames(path, raw))


class Table:
    """An sf table: columns (names in order), units (name -> unit), header
    (list of (key, value) in file order), t[name] -> numpy array (NaN where
    undefined), len(t) rows."""

    def __init__(self, columns, units, header, data):
        self.columns, self.units, self.header, self.data = columns, units, header, data

    def __getitem__(self, name):
        return self.data[name]

    def __contains__(self, name):
        return name in self.data

    def __len__(self):
        return len(self.data[self.columns[0]]) if self.columns else 0

    def meta(self, key, default=None):
        """the first header value of key (e.g. "phi_mean"), as text"""
        for k, v in self.header:
            if k == key:
                return v
        return default

    def meta_all(self, key):
        """every value of a repeated key (history, input, scene lines)"""
        return [v for k, v in self.header if k == key]

    def array(self):
        """a numpy structured array, one field per column"""
        out = np.empty(len(self), dtype=[(c, "f8") for c in self.columns])
        for c in self.columns:
            out[c] = self.data[c]
        return out

    def to_pandas(self):
        import pandas
        return pandas.DataFrame({c: self.data[c] for c in self.columns})


def _value(text):
    if text in ("nan", "NaN", "-"):
        return math.nan
    return float(text)


def _read_table_h5(path):
    import h5py
    with h5py.File(path, "r") as f:
        group = None
        for name in f:
            if isinstance(f[name], h5py.Group) and "columns" in f[name].attrs:
                group = f[name]
                break
        if group is None:
            raise FormatError("%s: no table in this HDF5 file (a group with a 'columns' attribute)" % path)
        columns = [_h5_text(c) for c in group.attrs["columns"]]
        data = {c: np.asarray(group[c][:], dtype=float) for c in columns}
        units = {c: _h5_text(group[c].attrs.get("unit", "-")) for c in columns}
        header = []
        for key in group.attrs:  # creation order: the header order of the text form
            if key in ("columns", "sf_table", "undefined"):
                continue
            for line in _h5_text(group.attrs[key]).split("\n"):
                header.append((key, line))
        return Table(columns, units, header, data)


def read_table(path):
    """Read a table written by sf-bin, sf-fit or sf-predict: text (this
    version, with the names on the first line and 'nan', or version 1 with a
    '# columns' line and '-') or HDF5."""
    with open(path, "rb") as fp:
        if fp.read(8) == HDF5_MAGIC:
            return _read_table_h5(path)
    columns, units, header, rows = None, None, [], []
    with open(path) as fp:
        for number, line in enumerate(fp, 1):
            line = line.rstrip("\r\n")
            if line.startswith("#"):
                body = line[1:].lstrip(" ") if line.startswith("# ") else line[1:]
                if body.startswith("sf-table "):
                    continue
                if body.startswith("columns\t"):
                    columns = body.split("\t")[1:]
                elif body.startswith("units\t"):
                    units = body.split("\t")[1:]
                else:
                    key, _, val = body.partition(" ")
                    header.append((key, val))
            elif not line:
                continue
            elif columns is None:
                columns = line.split("\t")
            else:
                vals = line.split("\t")
                if len(vals) != len(columns):
                    raise FormatError("%s:%d: %d values, expected %d" % (path, number, len(vals), len(columns)))
                try:
                    rows.append([_value(v) for v in vals])
                except ValueError:
                    raise FormatError("%s:%d: expected numbers or 'nan'" % (path, number)) from None
    if columns is None:
        raise FormatError("%s: not an sf table (no column names)" % path)
    a = np.array(rows, dtype=float).reshape(len(rows), len(columns))
    data = {c: a[:, j].copy() for j, c in enumerate(columns)}
    units = dict(zip(columns, units if units and len(units) == len(columns) else ["-"] * len(columns)))
    return Table(columns, units, header, data)


def mdanalysis_universe(path):
    """An MDAnalysis Universe over an H5MD file sf wrote, in sf's units (lengths
    in a, time in rho a^2/eta: MDAnalysis must not convert them), with the
    radii and the species (types "0" small, "1" large) of the first frame."""
    import MDAnalysis
    import h5py
    with h5py.File(path, "r") as f:
        part = f["particles/all"]
        n = part["position/value"].shape[1]
        radius = part["radius/value"][0] if "radius" in part else None
        species = part["species/value"][0] if "species" in part else None
    u = MDAnalysis.Universe.empty(n, trajectory=False)
    u.load_new(path, format="H5MD", convert_units=False)
    if radius is not None:
        u.add_TopologyAttr("radii", np.asarray(radius, dtype=float))
    if species is not None:
        u.add_TopologyAttr("types", [str(int(s)) for s in species])
    return u
