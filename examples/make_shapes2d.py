"""Procedural 2D example shapes for planar puzzles (made here, free to use without
restriction, like make_meshes.py's).

    python examples/make_shapes2d.py    # writes examples/heart.svg and examples/cat.png

- heart.svg: a heart, one closed path of two cubic Bezier lobes meeting at a point,
  100 x 90 user units (SVG's y down: the point is at the bottom)
- cat.png:   a sitting cat's silhouette, black on white, 400 x 400 pixels (Pillow:
  an ellipse body, a disc head, two triangle ears and a tail)
"""

from pathlib import Path

HERE = Path(__file__).resolve().parent

HEART = """<svg xmlns="http://www.w3.org/2000/svg" width="100" height="90" viewBox="0 0 100 90">
  <path fill="#c0392b" d="M 50 88 C 20 64 0 46 0 26 C 0 10 12 0 26 0 C 37 0 45 6 50 16
    C 55 6 63 0 74 0 C 88 0 100 10 100 26 C 100 46 80 64 50 88 Z"/>
</svg>
"""


def cat(path):
    from PIL import Image, ImageDraw

    im = Image.new("L", (400, 400), 255)
    d = ImageDraw.Draw(im)
    d.ellipse((90, 150, 300, 390), fill=0)  # body
    d.ellipse((120, 40, 260, 180), fill=0)  # head
    d.polygon([(122, 100), (132, 0), (195, 60)], fill=0)  # left ear
    d.polygon([(258, 100), (248, 0), (185, 60)], fill=0)  # right ear
    d.rounded_rectangle((260, 330, 380, 372), radius=20, fill=0)  # tail along the floor
    im.save(path, optimize=True)


def main():
    (HERE / "heart.svg").write_text(HEART, encoding="utf-8")
    cat(HERE / "cat.png")
    print("examples/heart.svg, examples/cat.png")


if __name__ == "__main__":
    main()
