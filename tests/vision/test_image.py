import numpy as np
import pytest
from PIL import Image

from mechrec.errors import InputError
from mechrec.vision import ink_gray, load_image, paper_normalize, rescale


def _rgb():
    a = np.full((30, 40, 3), 255, np.uint8)
    a[10:20, 5:15] = (200, 0, 0)  # red ink
    a[5:8, 20:35] = (0, 0, 180)  # blue ink
    return a


@pytest.mark.parametrize("suffix", ["png", "jpg", "bmp", "tif", "gif"])
def test_formats_load_as_floats_in_unit_range(tmp_path, suffix):
    p = tmp_path / f"a.{suffix}"
    Image.fromarray(_rgb()).save(p)
    img = load_image(p)
    assert img.shape[:2] == (30, 40)
    assert img.dtype == np.float32 and 0 <= img.min() and img.max() <= 1
    assert ink_gray(img)[15, 10] < 0.3 and ink_gray(img)[0, 0] > 0.9


def test_grayscale_palette_and_16_bit(tmp_path):
    g = (np.arange(30 * 40).reshape(30, 40) % 256).astype(np.uint8)
    Image.fromarray(g).save(tmp_path / "g.png")
    assert load_image(tmp_path / "g.png").ndim == 2
    Image.fromarray(_rgb()).convert("P").save(tmp_path / "p.png")
    assert load_image(tmp_path / "p.png").shape == (30, 40, 3)
    g16 = (np.linspace(0, 65535, 30 * 40).reshape(30, 40)).astype(np.uint16)
    Image.fromarray(g16).save(tmp_path / "g16.png")
    img = load_image(tmp_path / "g16.png")
    assert img.ndim == 2 and img.max() == pytest.approx(1.0, abs=1e-3) and img.min() == 0


def test_transparent_pixels_become_paper(tmp_path):
    a = np.zeros((20, 20, 4), np.uint8)  # fully transparent black
    a[5:10, 5:10] = (0, 0, 0, 255)
    Image.fromarray(a, "RGBA").save(tmp_path / "t.png")
    img = load_image(tmp_path / "t.png")
    gray = ink_gray(img)
    assert gray[0, 0] == pytest.approx(1.0) and gray[7, 7] == pytest.approx(0.0)


def test_gif_first_frame(tmp_path):
    frames = [Image.fromarray(np.full((16, 16), v, np.uint8)) for v in (0, 255)]
    frames[0].save(tmp_path / "a.gif", save_all=True, append_images=frames[1:])
    assert load_image(tmp_path / "a.gif").max() < 0.1


def test_exif_orientation_is_honoured(tmp_path):
    a = np.full((20, 40, 3), 255, np.uint8)
    a[:, :5] = 0  # ink on the left edge
    im = Image.fromarray(a)
    exif = im.getexif()
    exif[0x0112] = 6  # rotate 90 degrees clockwise on display
    im.save(tmp_path / "r.jpg", exif=exif, quality=95)
    img = ink_gray(load_image(tmp_path / "r.jpg"))
    assert img.shape == (40, 20)
    assert img[:5].mean() < 0.2 and img[-5:].mean() > 0.8  # the left edge is now on top


@pytest.mark.parametrize("content,problem", [(b"", "empty"), (b"hello, I am text\n", "not a readable image"),
                                             (b"\x89PNG\r\n\x1a\n" + b"\0" * 40, "image")])
def test_not_an_image_is_one_line_input_error(tmp_path, content, problem):
    p = tmp_path / "bad.png"
    p.write_bytes(content)
    with pytest.raises(InputError) as exc:
        load_image(p)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(str(p)) and problem in msg


def test_truncated_png_and_tiny_image(tmp_path):
    Image.fromarray(_rgb()).save(tmp_path / "ok.png")
    data = (tmp_path / "ok.png").read_bytes()
    (tmp_path / "cut.png").write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match=r"cut\.png"):
        load_image(tmp_path / "cut.png")
    Image.new("RGB", (1, 1), "white").save(tmp_path / "one.png")
    with pytest.raises(InputError, match="too small"):
        load_image(tmp_path / "one.png")
    with pytest.raises(InputError, match="no such file"):
        load_image(tmp_path / "missing.png")


def test_ink_gray_keeps_coloured_ink_dark_where_luminance_fades_it():
    yellowish = np.ones((4, 4, 3), np.float32)
    yellowish[..., 2] = 0.0  # pure yellow ink
    red = np.zeros((4, 4, 3), np.float32)
    red[..., 0] = 1.0
    luminance = lambda im: im @ np.array([0.299, 0.587, 0.114], np.float32)  # noqa: E731
    for ink in (yellowish, red):
        assert ink_gray(ink).max() == 0.0
    assert luminance(yellowish).min() > 0.85  # what a plain conversion would give


def test_ink_gray_is_the_minimum_over_the_first_three_channels_on_light_paper():
    rng = np.random.default_rng(0)
    for channels in (1, 2, 3, 4):
        image = (0.45 + 0.55 * rng.random((5, 7, channels))).astype(np.float32)
        np.testing.assert_array_equal(ink_gray(image), image[..., :3].min(axis=2))


def test_ink_gray_reads_a_page_dark_in_every_channel_inverted():
    """Light or coloured ink on a black page comes out dark on light, as the same drawing on white paper."""
    rng = np.random.default_rng(1)
    # values k / 256, so that 1 - (1 - v) is v exactly
    page = rng.integers(116, 257, (40, 60, 3)).astype(np.float32) / 256  # a light page, ink of every colour
    page[5:9] = rng.integers(0, 257, (4, 60, 3)) * np.array([1, 0.25, 0.25], np.float32) // 1 / 256  # reddish ink
    np.testing.assert_array_equal(ink_gray(1.0 - page), ink_gray(page))  # its negative reads the same
    np.testing.assert_array_equal(ink_gray(1.0 - page[..., 0]), ink_gray(page[..., 0]))  # so does a gray one
    dark = np.zeros((40, 60, 3), np.float32)
    dark[10:12, 5:55] = [1.0, 1.0, 0.0]  # a yellow line on black
    dark[20:23, 5:55] = [0.1, 0.2, 0.9]  # a blue one
    gray = ink_gray(dark)
    assert gray[0, 0] == 1.0 and gray[10, 20] == 0.0 and gray[21, 20] < 0.15
    # a page with much ink but a light median pixel is left as it is: only the page decides
    inked = np.ones((40, 60, 3), np.float32)
    inked[:18] = 0.0
    np.testing.assert_array_equal(ink_gray(inked), inked.min(axis=2))


def test_paper_normalize_stretches_faint_scans_and_leaves_blank_pages_blank():
    rng = np.random.default_rng(0)
    page = np.full((100, 100), 0.8, np.float32) + rng.normal(0, 0.01, (100, 100)).astype(np.float32)
    blank = paper_normalize(page)
    assert blank.min() > 0.8
    page[40:60, 48:52] = 0.45  # faint ink
    out = paper_normalize(page)
    assert out[50, 50] < 0.05 and np.median(out) == pytest.approx(1.0, abs=0.05)


def test_rescale_size_and_identity():
    g = np.random.default_rng(1).random((60, 80)).astype(np.float32)
    assert rescale(g, 0.5).shape == (30, 40)
    assert rescale(g, 1.0) is not None and np.array_equal(rescale(g, 1.0), g)
