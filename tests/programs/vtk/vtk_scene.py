#!/usr/bin/python3
"""A lab's kind of VTK 9 program, for the integration tests: renders one scene through VTK's
own OpenGL 3.2 core-profile renderer (GLX) and writes what vtkWindowToImageFilter reads back
as a PNG. Deterministic: the same picture every run on one GL.

    vtk_scene.py SCENE OUT.png [--size WxH]

SCENE: surface (lit, smooth-shaded polygons from a contour filter, with a wireframe outline),
       volume (vtkGPUVolumeRayCastMapper: a 3D texture, GLSL ray casting into a framebuffer
       object), or both in one window.
"""

import argparse
import math
import sys

import vtk


def source_volume(n=48):
    """A smooth scalar field: three Gaussian blobs in a box, as unsigned chars (Debian's
    python3-vtk9 does not bring numpy, so plain Python)."""
    blobs = [(0.3, 0.35, 0.5, 0.16), (0.7, 0.6, 0.45, 0.2), (0.5, 0.75, 0.3, 0.12)]
    arr = vtk.vtkUnsignedCharArray()
    arr.SetNumberOfValues(n * n * n)
    i = 0
    for z in range(n):
        for y in range(n):
            for x in range(n):
                v = 0.0
                for bx, by, bz, r in blobs:
                    dx, dy, dz = x / n - bx, y / n - by, z / n - bz
                    v += math.exp(-(dx * dx + dy * dy + dz * dz) / (2 * r * r))
                arr.SetValue(i, int(min(255.0, 200.0 * v)))
                i += 1
    img = vtk.vtkImageData()
    img.SetDimensions(n, n, n)
    img.SetSpacing(1.0, 1.0, 1.0)
    img.GetPointData().SetScalars(arr)
    return img


def surface_actors(img):
    contour = vtk.vtkContourFilter()
    contour.SetInputData(img)
    contour.SetValue(0, 120)
    normals = vtk.vtkPolyDataNormals()
    normals.SetInputConnection(contour.GetOutputPort())
    mapper = vtk.vtkPolyDataMapper()
    mapper.SetInputConnection(normals.GetOutputPort())
    mapper.ScalarVisibilityOff()
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    actor.GetProperty().SetColor(0.9, 0.6, 0.3)
    actor.GetProperty().SetSpecular(0.4)
    outline = vtk.vtkOutlineFilter()
    outline.SetInputData(img)
    omapper = vtk.vtkPolyDataMapper()
    omapper.SetInputConnection(outline.GetOutputPort())
    oactor = vtk.vtkActor()
    oactor.SetMapper(omapper)
    oactor.GetProperty().SetColor(0.2, 0.9, 0.2)
    return [actor, oactor]


def volume_prop(img):
    mapper = vtk.vtkGPUVolumeRayCastMapper()
    mapper.SetInputData(img)
    mapper.SetBlendModeToComposite()
    color = vtk.vtkColorTransferFunction()
    color.AddRGBPoint(0, 0.0, 0.0, 0.0)
    color.AddRGBPoint(90, 0.2, 0.3, 1.0)
    color.AddRGBPoint(160, 1.0, 0.5, 0.2)
    color.AddRGBPoint(255, 1.0, 1.0, 0.9)
    opacity = vtk.vtkPiecewiseFunction()
    opacity.AddPoint(0, 0.0)
    opacity.AddPoint(60, 0.0)
    opacity.AddPoint(140, 0.25)
    opacity.AddPoint(255, 0.8)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    return volume


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene", choices=["surface", "volume", "both"])
    ap.add_argument("out")
    ap.add_argument("--size", default="400x300")
    a = ap.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    img = source_volume()
    ren = vtk.vtkRenderer()
    ren.SetBackground(0.1, 0.1, 0.2)
    if a.scene in ("surface", "both"):
        for actor in surface_actors(img):
            ren.AddActor(actor)
    if a.scene in ("volume", "both"):
        ren.AddVolume(volume_prop(img))
    win = vtk.vtkRenderWindow()
    win.SetSize(w, h)
    win.AddRenderer(ren)
    cam = ren.GetActiveCamera()
    cam.SetPosition(110, -60, 90)
    cam.SetFocalPoint(24, 24, 24)
    cam.SetViewUp(0, 0, 1)
    ren.ResetCameraClippingRange()
    win.Render()
    win.Render()
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.ReadFrontBufferOff()
    grab.Update()
    writer = vtk.vtkPNGWriter()
    writer.SetFileName(a.out)
    writer.SetInputConnection(grab.GetOutputPort())
    writer.Write()
    caps = [l.strip() for l in win.ReportCapabilities().splitlines() if "OpenGL" in l]
    print(f"vtk_scene: {a.scene} {w}x{h} -> {a.out}; {'; '.join(caps[:3])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
