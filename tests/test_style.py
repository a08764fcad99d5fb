"""One style for the page and the report: the report's matplotlib style (report/style.py) and the
page's Plotly template (app/style.py) name the same colours for the same things (STYLE.md, Figures).
The report does not import app/ (it would load Dash and Plotly to draw with matplotlib), so the two
modules each hold the values and this test keeps them equal."""
from app import style as page
from report import style as report


def test_branch_and_kind_colours_are_the_pages():
    assert report.BRANCH_COLOURS == page.BRANCH_COLOURS
    assert report.KIND_COLOURS == page.KIND_COLOURS


def test_colour_maps_are_the_pages():
    assert report.FREQUENCY_CMAP == page.SCALES["Omega_cr"][1]
    assert report.GAIN_CMAP == page.SCALES["abs_c_cr"][1]
