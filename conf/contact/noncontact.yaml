# Permanent contact: the contact force may go negative.
name: noncontact
