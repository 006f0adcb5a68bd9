"""The Overcooked-AI human trials: fetch, read (2019 and 2020 schemas), convert to xcook specs and logs."""
