"""``catstudy browse [STORE]``: a local web page over a result store.

:mod:`.data` answers the page's questions from the store (plain dicts: the JSON API),
:mod:`.server` serves them and the page (``page.html``, Plotly.js from the installed
``plotly`` package: nothing is fetched from the network) on 127.0.0.1, :mod:`.cli` is the
command. The store is only read.
"""
