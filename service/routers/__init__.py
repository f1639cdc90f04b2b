"""Thin routers: parse, call the domain off the event loop, answer."""
