# Makes the test JPEGs in this folder (run with Pillow installed: python3 make_jpegs.py).
# 32x32 pixels, four 16x16 quadrants: red top-left, green top-right,
# blue bottom-left, white bottom-right; the gray one has 0/85/170/255 quadrants.
from PIL import Image

def quadrants(mode, tl, tr, bl, br):
    img = Image.new(mode, (32, 32))
    for y in range(32):
        for x in range(32):
            img.putpixel((x, y), (tl, tr, bl, br)[(y >= 16) * 2 + (x >= 16)])
    return img

rgb = quadrants("RGB", (255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 255))
rgb.save("quadrants_baseline.jpg", quality=95, subsampling=0)
rgb.save("quadrants_progressive.jpg", quality=95, subsampling=2, progressive=True)
quadrants("L", 0, 85, 170, 255).save("quadrants_gray.jpg", quality=95)
