#!/usr/bin/env python3
"""check_report.py DIR PNG... [--table WORD ...]: DIR/plots/ holds each named PNG, each a real PNG
(signature and IHDR) of at least 800 x 500 px and more than 1 KiB; DIR/report.html names every one
(plots/<name>), embeds each as a base64 data URI that decodes to the same bytes as the file, and
holds a <table> with every WORD. Only the standard library: the check does not trust the code under
test's own libraries."""
import base64
import re
import struct
import sys


def png_size(data, name):
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit(f"FAIL: {name} is not a PNG (signature)")
    length, kind = struct.unpack(">I4s", data[8:16])
    if kind != b"IHDR" or length != 13:
        sys.exit(f"FAIL: {name}: first chunk is not IHDR")
    return struct.unpack(">II", data[16:24])


def main():
    args = sys.argv[1:]
    words = []
    if "--table" in args:
        i = args.index("--table")
        args, words = args[:i], args[i + 1:]
    folder, pngs = args[0], args[1:]
    with open(f"{folder}/report.html", encoding="utf-8") as f:
        page = f.read()
    if not page.lstrip().lower().startswith("<!doctype html>"):
        sys.exit("FAIL: report.html does not start with <!DOCTYPE html>")
    uris = re.findall(r'<img src="data:image/png;base64,([A-Za-z0-9+/=]+)" alt="plots/([^"]+)"', page)
    embedded = {name: base64.b64decode(b64) for b64, name in uris}
    for name in pngs:
        path = f"{folder}/plots/{name}"
        try:
            with open(path, "rb") as f:
                data = f.read()
        except OSError as e:
            sys.exit(f"FAIL: {path}: {e}")
        w, h = png_size(data, path)
        if len(data) < 1024 or w < 800 or h < 500:
            sys.exit(f"FAIL: {path}: {len(data)} bytes, {w} x {h} px (need > 1 KiB, >= 800 x 500)")
        if f"plots/{name}" not in page:
            sys.exit(f"FAIL: report.html does not name plots/{name}")
        if embedded.get(name) != data:
            sys.exit(f"FAIL: report.html does not embed plots/{name} (or embeds other bytes)")
        print(f"ok  {name}: {w} x {h} px, {len(data)} bytes")
    if re.search(r'src="(?!data:)', page) or re.search(r'href="(?!#)', page):
        sys.exit("FAIL: report.html refers to an outside file (not self-contained)")
    tables = re.findall(r"<table>.*?</table>", page, re.S)
    if words and not tables:
        sys.exit("FAIL: report.html holds no table")
    for w in words:
        if not any(re.search(rf">\s*{re.escape(w)}\s*<", t) for t in tables):
            sys.exit(f"FAIL: no table cell '{w}' in report.html")
    print(f"ok  report.html: {len(pngs)} figures embedded, table cells {' '.join(words) or '-'}")


main()
