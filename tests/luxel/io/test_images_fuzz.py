"""Fuzzing the image readers: ``read_image`` and ``decode_image`` return an image or
raise one LuxelError, within the sandbox's memory and time limits, on hostile PNG,
Radiance HDR, OpenEXR, JPEG, TGA and BMP files (input classes: ``luxel_fuzz.images``)."""

import pytest
from hypothesis import given
from luxel_fuzz import check, check_known, fuzz_settings, known_cases
from luxel_fuzz.images import image_cases


@fuzz_settings(150)
@given(case=image_cases(("png",)))
def test_png(case):
    check(case)


@fuzz_settings(150)
@given(case=image_cases(("hdr",)))
def test_radiance_hdr(case):
    check(case)


@fuzz_settings(150)
@given(case=image_cases(("exr",)))
def test_openexr(case):
    check(case)


@fuzz_settings(150)
@given(case=image_cases(("jpg", "tga", "bmp")))
def test_jpeg_tga_bmp(case):
    check(case)


@fuzz_settings(100)
@given(case=image_cases(("png", "jpg"), reader="decode"))
def test_decode_image_bytes(case):
    check(case)


@pytest.mark.parametrize("case", known_cases("png", "jpg", "hdr", "exr", "tga", "bmp"))
def test_found_faults_stay_fixed(case):
    check_known(case)
