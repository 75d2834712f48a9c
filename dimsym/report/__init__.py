"""Renderings of a `Result`: the JSON contract, Markdown, the terminal table, LaTeX, a plot.

Takes a `Result` and gives text; reads nothing but its attributes, so it imports only the
result types and the version.
"""
