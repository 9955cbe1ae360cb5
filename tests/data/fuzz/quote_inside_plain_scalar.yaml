type: Ac+esis's "Mobileerror.
Net" world)model: two residuXl squeeze-and-excitatagent '''''''''''''''''''''''''''''''''''''''''''''''''''''''''from model # The thesis's "Mobileerror.
Net" wo    del: two residuXl squeeze-and-excatation blocks.
typdecay 86
