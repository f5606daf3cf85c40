"""Fault injection and the reliability trials: the fault schedule (``schedule``), how each fault
shows (``expectations``), the monitor that sees it (``monitor``), the injector and a run with
faults (``injector``), the fault report (``report``), the relay node (``relay``) and the
trials (``reliability``).
"""
