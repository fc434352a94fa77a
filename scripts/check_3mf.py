#!/usr/bin/env python3
"""Reads a 3MF file with lib3mf (the 3MF Consortium's reference library, PyPI `lib3mf`), an
independent check of mia's 3MF writer, and prints a JSON summary: unit, vertex and triangle
counts, the colours the triangle corners use (Materials extension colour groups) with their
counts, the mean corner colour, and the metadata. Used by tests/export_cli.rs.

Usage: check_3mf.py FILE.3mf
"""
import json
import sys

import lib3mf


def main(path):
    wrapper = lib3mf.get_wrapper()
    model = wrapper.CreateModel()
    reader = model.QueryReader("3mf")
    reader.SetStrictModeActive(False)
    reader.ReadFromFile(path)
    warnings = {}
    for i in range(reader.GetWarningCount()):
        code, text = reader.GetWarning(i)
        warnings[text] = warnings.get(text, 0) + 1
    objects = model.GetMeshObjects()
    vertices = triangles = 0
    colours = {}
    total = [0.0, 0.0, 0.0]
    corners = 0
    groups = {}
    while objects.MoveNext():
        mesh = objects.GetCurrentMeshObject()
        vertices += mesh.GetVertexCount()
        triangles += mesh.GetTriangleCount()
        for props in mesh.GetAllTriangleProperties():
            if props.ResourceID == 0:
                continue
            if props.ResourceID not in groups:
                groups[props.ResourceID] = model.GetColorGroupByID(props.ResourceID)
            group = groups[props.ResourceID]
            for pid in props.PropertyIDs:
                c = group.GetColor(pid)
                key = "#%02X%02X%02X" % (c.Red, c.Green, c.Blue)
                colours[key] = colours.get(key, 0) + 1
                total[0] += c.Red / 255.0
                total[1] += c.Green / 255.0
                total[2] += c.Blue / 255.0
                corners += 1
    meta = model.GetMetaDataGroup()
    metadata = {}
    for i in range(meta.GetMetaDataCount()):
        m = meta.GetMetaData(i)
        metadata[m.GetKey()] = m.GetValue()
    units = ["micron", "millimeter", "centimeter", "inch", "foot", "meter"]
    print(json.dumps({
        "unit": units[int(model.GetUnit())],
        "vertices": vertices,
        "triangles": triangles,
        "coloured_corners": corners,
        "colours": colours,
        "mean_colour": [t / corners for t in total] if corners else None,
        "metadata": metadata,
        "warnings": warnings,
    }))


if __name__ == "__main__":
    main(sys.argv[1])
