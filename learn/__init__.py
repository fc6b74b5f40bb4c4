"""learning side: scenes, labels, AFP-Net; knows no PDDL"""
